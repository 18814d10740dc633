//! The closed-form collision kernels against independent oracles: parry's
//! GJK on the same cores (the implementation they replaced) when apart, a
//! brute-force hull of the vertex differences for penetration depths, the
//! seed's closed forms, point-in-box formulas, pushing a penetrating
//! segment out by the reported depth, and finite differences of rigid
//! motions. Includes the degenerate cases: zero-length and parallel
//! segments, segments through a box's face, edge and corner, and a segment
//! lying flat in a plate.

use super::collision::{
    check_witnesses, fixed_pair, point_parallelogram, seed_point_segment, seed_segment_plate,
    seed_segment_segment, v3,
};
use adjconf::collision::{Obstacle, PairClearance};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query::details::contact_support_map_support_map;
use parry3d_f64::shape::{Cuboid, Segment, SupportMap};
use proptest::prelude::*;

type V = Vector3<f64>;

// ---------------------------------------------------------------------------
// Oracles.
// ---------------------------------------------------------------------------

/// The plate's core for parry: support over the four corners.
struct Quad([Point3<f64>; 4]);

impl Quad {
    fn new(p: &[V; 3]) -> Self {
        Quad([
            p[0].into(),
            p[1].into(),
            (p[1] + p[2] - p[0]).into(),
            p[2].into(),
        ])
    }
}

impl SupportMap for Quad {
    fn local_support_point(&self, dir: &V) -> Point3<f64> {
        *self
            .0
            .iter()
            .max_by(|x, y| x.coords.dot(dir).total_cmp(&y.coords.dot(dir)))
            .unwrap()
    }
}

/// Parry's distance (GJK, exact on polytopes) between the segment `a–b`
/// and a support-mapped core placed at `pose`, when they are apart.
fn parry_distance<G: SupportMap>(a: &V, b: &V, core: &G, pose: &Isometry3<f64>) -> f64 {
    let segment = Segment::new((*a).into(), (*b).into());
    contact_support_map_support_map(pose, &segment, core, f64::INFINITY)
        .expect("parry answers")
        .dist
}

/// Penetration depth of two overlapping polytopes given by their vertices:
/// the distance from the origin to the boundary of the hull of the vertex
/// differences `y − x`, as the smallest offset of a supporting plane,
/// trying the plane through every three of them. (EPA is no oracle here:
/// on a thin box it stopped short of the depth by a third.)
fn hull_depth(obstacle: &[V], segment: [&V; 2]) -> f64 {
    let points: Vec<V> = obstacle
        .iter()
        .flat_map(|y| segment.iter().map(move |x| y - *x))
        .collect();
    let mut best = f64::INFINITY;
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            for k in j + 1..points.len() {
                let n = (points[j] - points[i]).cross(&(points[k] - points[i]));
                if n.norm() < 1e-9 {
                    continue;
                }
                let n = n.normalize();
                let offset = n.dot(&points[i]);
                let (lo, hi) =
                    points
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                            let h = n.dot(p) - offset;
                            (lo.min(h), hi.max(h))
                        });
                if hi <= 1e-12 {
                    best = best.min(offset);
                }
                if lo >= -1e-12 {
                    best = best.min(-offset);
                }
            }
        }
    }
    best
}

#[derive(Debug, Clone)]
struct BoxCase {
    center: V,
    half: V,
    rpy: [f64; 3],
}

impl BoxCase {
    fn rotation(&self) -> Matrix3<f64> {
        Obstacle::box_rotation(self.rpy)
    }

    fn obstacle(&self) -> Obstacle {
        Obstacle::Box {
            center: self.center,
            half_extents: self.half,
            rpy: self.rpy,
        }
    }

    fn local(&self, x: &V) -> V {
        self.rotation().transpose() * (x - self.center)
    }

    fn parry_distance(&self, a: &V, b: &V) -> f64 {
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            self.rotation(),
        ));
        let pose = Isometry3::from_parts(Translation3::from(self.center), rotation);
        parry_distance(a, b, &Cuboid::new(self.half), &pose)
    }

    fn corners(&self) -> Vec<V> {
        let mut out = Vec::new();
        for s in 0..8 {
            let sign = |bit: usize| if s >> bit & 1 == 1 { 1.0 } else { -1.0 };
            let local = V::new(
                sign(0) * self.half.x,
                sign(1) * self.half.y,
                sign(2) * self.half.z,
            );
            out.push(self.center + self.rotation() * local);
        }
        out
    }

    /// Signed distance of a point to the box by the point formulas: the
    /// distance to the clamped point outside, minus the distance to the
    /// nearest face inside.
    fn point_signed(&self, x: &V) -> f64 {
        let l = self.local(x);
        let outside = l.zip_map(&self.half, |li, hi| (li.abs() - hi).max(0.0));
        if outside.norm() > 0.0 {
            outside.norm()
        } else {
            -(0..3)
                .map(|i| self.half[i] - l[i].abs())
                .fold(f64::INFINITY, f64::min)
        }
    }

    /// How far the world point `x` is from the box's surface.
    fn off_surface(&self, x: &V) -> f64 {
        self.point_signed(x).abs()
    }
}

fn box_case() -> impl Strategy<Value = BoxCase> {
    (
        v3(),
        (0.05..0.5f64, 0.05..0.5f64, 0.05..0.5f64),
        prop::array::uniform3(-3.0..3.0f64),
    )
        .prop_map(|(center, h, rpy)| BoxCase {
            center,
            half: V::new(h.0, h.1, h.2),
            rpy,
        })
}

fn unit() -> impl Strategy<Value = V> {
    v3().prop_filter("a direction", |d| d.norm() > 0.1)
        .prop_map(|d| d.normalize())
}

/// Pushes a penetrating capsule out along `−normal` by `depth + gap`.
fn pushed_out(c: &PairClearance, a: &V, b: &V, r: f64, gap: f64) -> (V, V) {
    let shift = -c.normal * (-(c.distance + r) + gap);
    (a + shift, b + shift)
}

// ---------------------------------------------------------------------------
// Boxes.
// ---------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn capsule_box_apart_matches_gjk(
        a in v3(), b in v3(), g in box_case(), r in 0.01..0.2f64,
    ) {
        let want = g.parry_distance(&a, &b);
        prop_assume!(want > 1e-4);
        let got = fixed_pair(a, b, r, g.obstacle());
        prop_assert!((got.distance + r - want).abs() < 1e-9, "{} vs gjk {want}", got.distance + r);
        check_witnesses(&got, &a, &b, r, 1e-9);
        prop_assert!(g.off_surface(&got.witness_obstacle) < 1e-9);
    }

    /// A segment through a random interior point: the depth is the hull
    /// distance, the witnesses lie on both surfaces, and pushing the segment
    /// out by the depth along the normal leaves it just clear of the box.
    #[test]
    fn capsule_through_box_depth_is_the_hull_distance_and_pushes_out(
        g in box_case(), inner in prop::array::uniform3(-0.95..0.95f64), dir in unit(),
        before in 0.0..1.0f64, after in 0.0..1.0f64, r in 0.01..0.2f64,
    ) {
        let q = g.center + g.rotation() * V::new(inner[0] * g.half.x, inner[1] * g.half.y, inner[2] * g.half.z);
        let (a, b) = (q - dir * before, q + dir * after);
        let got = fixed_pair(a, b, r, g.obstacle());
        let core = got.distance + r;
        prop_assert!(core < 0.0, "an interior point: {core}");
        let hull = hull_depth(&g.corners(), [&a, &b]);
        prop_assert!((core + hull).abs() < 1e-9, "{core} vs hull {}", -hull);
        check_witnesses(&got, &a, &b, r, 1e-9);
        prop_assert!(g.off_surface(&got.witness_obstacle) < 1e-9);
        let gap = 1e-6;
        let (pa, pb) = pushed_out(&got, &a, &b, r, gap);
        let after_push = g.parry_distance(&pa, &pb);
        prop_assert!((after_push - gap).abs() < 1e-9, "pushed out by the depth: {after_push}");
    }

    #[test]
    fn point_against_box_matches_the_point_formulas(
        x in v3(), g in box_case(), r in 0.01..0.2f64,
    ) {
        let got = fixed_pair(x, x, r, g.obstacle());
        let want = g.point_signed(&x);
        prop_assert!((got.distance + r - want).abs() < 1e-12, "{} vs {want}", got.distance + r);
        check_witnesses(&got, &x, &x, r, 1e-12);
        prop_assert!(g.off_surface(&got.witness_obstacle) < 1e-12);
    }
}

/// Segments through a face, past an edge and out of a corner of an
/// axis-aligned box, with the escapes worked out by hand.
#[test]
fn segment_through_box_face_edge_and_corner() {
    let r = 0.05;
    let shallow = BoxCase {
        center: V::zeros(),
        half: V::new(1.0, 0.5, 0.25),
        rpy: [0.0; 3],
    };
    let cube = BoxCase {
        center: V::zeros(),
        half: V::new(1.0, 1.0, 1.0),
        rpy: [0.0; 3],
    };
    let s = std::f64::consts::FRAC_1_SQRT_2;
    for (g, a, b, depth, normal) in [
        // Through the bottom face, ending 0.1 above the centre: out through
        // the bottom by 0.35 (the side faces are 0.4 and more away).
        (
            &shallow,
            V::new(0.2, 0.1, -0.3),
            V::new(0.2, 0.1, 0.1),
            0.35,
            V::z(),
        ),
        // Horizontal, across the vertical edge x = y = 1 at 0.05·√2 from it:
        // out past the edge, along (1, 1, 0)/√2.
        (
            &cube,
            V::new(0.95 - 2.0, 0.95 + 2.0, 0.0),
            V::new(0.95 + 2.0, 0.95 - 2.0, 0.0),
            0.05 * 2f64.sqrt(),
            V::new(-s, -s, 0.0),
        ),
        // From inside near the corner (1, 1, 1) out through it: out
        // through the face x = 1, 0.1 away.
        (
            &cube,
            V::new(0.9, 0.85, 0.8),
            V::new(1.9, 1.85, 1.8),
            0.1,
            -V::x(),
        ),
    ] {
        let got = fixed_pair(a, b, r, g.obstacle());
        assert!(
            (got.distance + r + depth).abs() < 1e-12,
            "{a:?}–{b:?}: {} vs {}",
            got.distance + r,
            -depth
        );
        assert!(
            (got.normal - normal).norm() < 1e-12,
            "{a:?}–{b:?}: normal {:?}",
            got.normal
        );
        check_witnesses(&got, &a, &b, r, 1e-12);
        assert!(g.off_surface(&got.witness_obstacle) < 1e-12);
        assert!((hull_depth(&g.corners(), [&a, &b]) - depth).abs() < 1e-12);
    }
}

// ---------------------------------------------------------------------------
// Plates.
// ---------------------------------------------------------------------------

fn plate() -> impl Strategy<Value = [V; 3]> {
    prop::array::uniform3(v3()).prop_filter("not collinear", |p| {
        (p[1] - p[0]).cross(&(p[2] - p[0])).norm() > 0.05
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn capsule_plate_apart_matches_gjk(
        a in v3(), b in v3(), p in plate(), r in 0.01..0.2f64, e in 0.001..0.1f64,
    ) {
        let want = parry_distance(&a, &b, &Quad::new(&p), &Isometry3::identity());
        prop_assume!(want > 1e-4);
        let got = fixed_pair(a, b, r, Obstacle::Plate { vertices: p, half_thickness: e });
        prop_assert!((got.distance + r + e - want).abs() < 1e-9, "{} vs gjk {want}", got.distance + r + e);
        check_witnesses(&got, &a, &b, r, 1e-9);
        prop_assert!((point_parallelogram(&got.witness_obstacle, &p) - e).abs() < 1e-9);
    }

    /// A segment crossing the plate at a random interior point: the depth
    /// is the hull distance, and pushing the segment out by it leaves the
    /// cores just apart by the seed's formula.
    #[test]
    fn capsule_through_plate_depth_is_the_hull_distance_and_pushes_out(
        p in plate(), s in 0.02..0.98f64, t in 0.02..0.98f64, dir in unit(),
        before in 0.0..1.0f64, after in 0.0..1.0f64, r in 0.01..0.2f64, e in 0.001..0.1f64,
    ) {
        let q = p[0] + (p[1] - p[0]) * s + (p[2] - p[0]) * t;
        let (a, b) = (q - dir * before, q + dir * after);
        let got = fixed_pair(a, b, r, Obstacle::Plate { vertices: p, half_thickness: e });
        let core = got.distance + r + e;
        prop_assert!(core <= 0.0, "a crossing: {core}");
        let hull = hull_depth(&Quad::new(&p).0.map(|c| c.coords), [&a, &b]);
        prop_assert!((core + hull).abs() < 1e-9, "{core} vs hull {}", -hull);
        check_witnesses(&got, &a, &b, r, 1e-9);
        prop_assert!((point_parallelogram(&got.witness_obstacle, &p) - e).abs() < 1e-9);
        let gap = 1e-6;
        let (pa, pb) = pushed_out(&got, &a, &b, r + e, gap);
        let after_push = seed_segment_plate(&pa, &pb, &p);
        prop_assert!((after_push - gap).abs() < 1e-9, "pushed out by the depth: {after_push}");
    }
}

/// Tilting a segment that lies flat in a plate by a nanoradian changes its
/// clearance by as little: the flat case is the limit of the crossing one.
#[test]
fn a_nearly_flat_segment_in_a_plate_is_continuous_with_the_flat_one() {
    let p = [V::zeros(), V::x(), V::y()];
    let (r, e) = (0.05, 0.01);
    for tilt in [0.0, 1e-9, -1e-9] {
        let (a, b) = (V::new(0.2, 0.5, -0.3 * tilt), V::new(0.8, 0.5, 0.3 * tilt));
        let got = fixed_pair(
            a,
            b,
            r,
            Obstacle::Plate {
                vertices: p,
                half_thickness: e,
            },
        );
        assert!(
            (got.distance + r + e).abs() < 1e-9,
            "tilt {tilt}: {}",
            got.distance
        );
        assert!((got.normal.z.abs() - 1.0).abs() < 1e-9, "tilt {tilt}");
        check_witnesses(&got, &a, &b, r, 1e-9);
    }
}

// ---------------------------------------------------------------------------
// Points and segments, degenerate cases.
// ---------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn zero_length_segments_match_point_formulas(
        x in v3(), c in v3(), d in v3(), p in plate(), r in 0.01..0.2f64, r2 in 0.01..0.2f64,
    ) {
        let sphere = fixed_pair(x, x, r, Obstacle::Sphere { center: c, radius: r2 });
        prop_assert!((sphere.distance - ((x - c).norm() - r - r2)).abs() < 1e-12);
        check_witnesses(&sphere, &x, &x, r, 1e-12);
        let capsule = fixed_pair(x, x, r, Obstacle::Capsule { from: c, to: d, radius: r2 });
        prop_assert!((capsule.distance - (seed_point_segment(&x, &c, &d) - r - r2)).abs() < 1e-12);
        check_witnesses(&capsule, &x, &x, r, 1e-12);
        // Against a zero-length capsule too: two points.
        let points = fixed_pair(x, x, r, Obstacle::Capsule { from: c, to: c, radius: r2 });
        prop_assert!((points.distance - sphere.distance).abs() < 1e-12);
        let plate = fixed_pair(x, x, r, Obstacle::Plate { vertices: p, half_thickness: r2 });
        prop_assert!((plate.distance - (point_parallelogram(&x, &p) - r - r2)).abs() < 1e-12);
        check_witnesses(&plate, &x, &x, r, 1e-12);
    }

    #[test]
    fn parallel_segments_match_the_closed_form(
        a in v3(), b in v3(), offset in v3(), alpha in -1.0..2.0f64, beta in -1.0..2.0f64,
        r1 in 0.01..0.3f64, r2 in 0.01..0.3f64, collinear in any::<bool>(),
    ) {
        prop_assume!((b - a).norm() > 0.01 && (alpha - beta).abs() > 0.01);
        let w = if collinear { V::zeros() } else { offset };
        let (c, d) = (a + w + (b - a) * alpha, a + w + (b - a) * beta);
        let got = fixed_pair(a, b, r1, Obstacle::Capsule { from: c, to: d, radius: r2 });
        let want = seed_segment_segment(&a, &b, &c, &d) - r1 - r2;
        prop_assert!((got.distance - want).abs() < 1e-9, "{} vs {want}", got.distance);
        check_witnesses(&got, &a, &b, r1, 1e-9);
        prop_assert!((seed_point_segment(&got.witness_obstacle, &c, &d) - r2).abs() < 1e-9);
    }
}

// ---------------------------------------------------------------------------
// Derivatives: moving the robot's segment rigidly by (δ, ω) about the
// origin changes the distance by −normal·(δ + ω × p), p the robot witness.
// ---------------------------------------------------------------------------

fn obstacle_of(kind: u8, c: V, d: V, p: [V; 3], g: &BoxCase) -> Obstacle {
    match kind {
        0 => Obstacle::Sphere {
            center: c,
            radius: 0.1,
        },
        1 => Obstacle::Capsule {
            from: c,
            to: d,
            radius: 0.05,
        },
        2 => Obstacle::Plate {
            vertices: p,
            half_thickness: 0.02,
        },
        _ => g.obstacle(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn distance_changes_by_minus_normal_dot_witness_velocity(
        a in v3(), b in v3(), c in v3(), d in v3(), p in plate(), g in box_case(),
        kind in 0u8..4, delta in v3(), omega in v3(),
    ) {
        let obstacle = obstacle_of(kind, c, d, p, &g);
        let r = 0.05;
        let moved = |h: f64| {
            let rot = Rotation3::new(omega * h);
            fixed_pair(rot * a + delta * h, rot * b + delta * h, r, obstacle.clone())
        };
        let at = moved(0.0);
        let h = 1e-6;
        let (plus, minus) = (moved(h), moved(-h));
        // Away from non-smooth points (the closest features change).
        prop_assume!((plus.normal - minus.normal).norm() < 1e-3);
        let fd = (plus.distance - minus.distance) / (2.0 * h);
        let want = -at.normal.dot(&(delta + omega.cross(&at.witness_robot)));
        prop_assert!((fd - want).abs() < 1e-5, "kind {kind}: {fd} vs {want} (d = {})", at.distance);
    }
}
