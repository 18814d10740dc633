//! Collision geometry against independent oracles: the seed's closed-form
//! cylisphere distances (001 §3.3, written out here), brute-force sampling
//! of both solids, finite differences, and dense sampling of motions and
//! spline pieces.

use adjconf::algorithm::{forward_kinematics, point_jacobian, Data};
use adjconf::collision::{
    clearance, in_collision, min_clearance, motion_clearance, piece_clearance, Clearances,
    MotionOptions, MotionProfile, Obstacle, PairClearance, Polygon, Scene,
};
use adjconf::model::{LinkCapsule, Model, Planar2rParams};
use adjconf::trajectory::SplinePiece;
use adjconf::Error;
use nalgebra::{Matrix3xX, Vector2, Vector3};
use proptest::prelude::*;

use crate::mixed_obstacles::mixed_obstacles;

type V = Vector3<f64>;

// ---------------------------------------------------------------------------
// The seed's closed forms (001 §3.3), as the oracle.
// ---------------------------------------------------------------------------

/// §3.3.1: distance from a point to a segment (the sphere centre to the
/// cylisphere's axis): clamp the projection parameter to [0, 1].
pub(crate) fn seed_point_segment(c: &V, p1: &V, p2: &V) -> f64 {
    let d = p2 - p1;
    let len2 = d.norm_squared();
    let t = if len2 > 0.0 {
        ((c - p1).dot(&d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p1 + d * t - c).norm()
}

/// §3.3.2, eqs. 36–42: closest points of the two infinite lines; when both
/// parameters lie in [0, 1] that is the answer, otherwise the smallest of
/// the clamped pair and the four end-point-to-segment distances.
pub(crate) fn seed_segment_segment(p1: &V, p2: &V, p3: &V, p4: &V) -> f64 {
    let (d1, d2, r) = (p2 - p1, p4 - p3, p1 - p3);
    let (a, e, b) = (d1.dot(&d1), d2.dot(&d2), d1.dot(&d2));
    let (c, f) = (d1.dot(&r), d2.dot(&r));
    let den = a * e - b * b;
    let ends = [
        seed_point_segment(p1, p3, p4),
        seed_point_segment(p2, p3, p4),
        seed_point_segment(p3, p1, p2),
        seed_point_segment(p4, p1, p2),
    ]
    .into_iter()
    .fold(f64::INFINITY, f64::min);
    if den <= 1e-14 * a * e {
        return ends; // parallel lines: an end point is a closest point
    }
    let t1 = (b * f - c * e) / den;
    let t2 = (a * f - b * c) / den;
    let (tt1, tt2) = (t1.clamp(0.0, 1.0), t2.clamp(0.0, 1.0));
    let d = (p1 + d1 * tt1 - (p3 + d2 * tt2)).norm();
    if tt1 == t1 && tt2 == t2 {
        d
    } else {
        d.min(ends)
    }
}

/// §3.3.3, eqs. 43–56 and Figure 8: distance between a segment and the
/// zero-thickness quadrilateral `P1, P2, P2 + P3 − P1, P3` when they do not
/// intersect. The end points' projections count when they fall inside the
/// quad (eq. 55); if both do and both ends are on the same side (eq. 56)
/// that is the answer; otherwise each edge is treated as a cylisphere.
pub(crate) fn seed_segment_plate(a: &V, b: &V, plate: &[V; 3]) -> f64 {
    let quad = [plate[0], plate[1], plate[1] + plate[2] - plate[0], plate[2]];
    let n = (quad[1] - quad[0]).cross(&(quad[3] - quad[0])).normalize();
    let inside =
        |p: &V| (0..4).all(|i| (quad[(i + 1) % 4] - quad[i]).cross(&(p - quad[i])).dot(&n) > 0.0);
    let (ha, hb) = ((a - quad[0]).dot(&n), (b - quad[0]).dot(&n));
    let (pa, pb) = (a - n * ha, b - n * hb);
    if ha * hb <= 0.0 && ha != hb {
        // The segment meets the plane: inside the quad it is a collision,
        // which the seed's derivation excludes (distance 0 here).
        let crossing = a + (b - a) * (ha / (ha - hb));
        if inside(&crossing) {
            return 0.0;
        }
    }
    let mut candidates = Vec::new();
    if inside(&pa) {
        candidates.push(ha.abs());
    }
    if inside(&pb) {
        candidates.push(hb.abs());
    }
    if candidates.len() == 2 && ha * hb > 0.0 {
        return ha.abs().min(hb.abs());
    }
    for i in 0..4 {
        candidates.push(seed_segment_segment(a, b, &quad[i], &quad[(i + 1) % 4]));
    }
    candidates.into_iter().fold(f64::INFINITY, f64::min)
}

// ---------------------------------------------------------------------------
// Helpers: a fixed capsule (on the base of a 0-joint robot) against one obstacle.
// ---------------------------------------------------------------------------

fn fixed_base() -> Model {
    Model::from_dh("fixed", adjconf::model::DhConvention::Standard, &[]).unwrap()
}

pub(crate) fn fixed_pair(a: V, b: V, radius: f64, obstacle: Obstacle) -> PairClearance {
    let model = fixed_base();
    let capsule = LinkCapsule {
        name: "probe".into(),
        body: 0,
        from: a,
        to: b,
        radius,
    };
    let scene = Scene::with_link_segments(&model, &[capsule], &[obstacle]).unwrap();
    let mut data = Data::new(&model);
    let mut out = Clearances::new(&scene);
    clearance(&model, &mut data, &scene, &[], &mut out).unwrap();
    out.pairs[0]
}

/// The witness points must lie on the two surfaces and realise the distance.
pub(crate) fn check_witnesses(c: &PairClearance, a: &V, b: &V, r: f64, tol: f64) {
    assert!(
        (c.normal.norm() - 1.0).abs() < 1e-9,
        "normal not unit: {c:?}"
    );
    let along = c.witness_obstacle - c.witness_robot;
    assert!(
        (along - c.normal * c.distance).norm() < tol,
        "witness_obstacle − witness_robot ≠ distance·normal: {c:?}"
    );
    let on_robot = seed_point_segment(&c.witness_robot, a, b);
    assert!(
        (on_robot - r).abs() < tol,
        "robot witness not on the capsule: {on_robot} vs {r}"
    );
}

pub(crate) fn v3() -> impl Strategy<Value = V> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(x, y, z)| V::new(x, y, z))
}

/// Brute force: the smallest distance between point samples of two cores.
fn sampled_min(xs: &[V], ys: &[V]) -> f64 {
    let mut best = f64::INFINITY;
    for x in xs {
        for y in ys {
            best = best.min((x - y).norm_squared());
        }
    }
    best.sqrt()
}

fn segment_samples(a: &V, b: &V, k: usize) -> Vec<V> {
    (0..=k)
        .map(|i| a + (b - a) * (i as f64 / k as f64))
        .collect()
}

fn plate_samples(p: &[V; 3], k: usize) -> Vec<V> {
    let mut out = Vec::new();
    for i in 0..=k {
        for j in 0..=k {
            let (u, v) = (i as f64 / k as f64, j as f64 / k as f64);
            out.push(p[0] + (p[1] - p[0]) * u + (p[2] - p[0]) * v);
        }
    }
    out
}

// ---------------------------------------------------------------------------
// Distances against the closed forms and brute force.
// ---------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn sphere_capsule_matches_closed_form_including_penetration(
        a in v3(), b in v3(), c in v3(), r1 in 0.01..0.5f64, r2 in 0.01..0.5f64,
    ) {
        let got = fixed_pair(a, b, r1, Obstacle::Sphere { center: c, radius: r2 });
        let want = seed_point_segment(&c, &a, &b) - r1 - r2;
        prop_assert!((got.distance - want).abs() < 1e-9, "{} vs {}", got.distance, want);
        check_witnesses(&got, &a, &b, r1, 1e-9);
        prop_assert!(((got.witness_obstacle - c).norm() - r2).abs() < 1e-9);
    }

    #[test]
    fn capsule_capsule_matches_closed_form_including_penetration(
        a in v3(), b in v3(), c in v3(), d in v3(), r1 in 0.01..0.3f64, r2 in 0.01..0.3f64,
        cylinder in any::<bool>(),
    ) {
        let obstacle = if cylinder {
            Obstacle::Cylinder { from: c, to: d, radius: r2 }
        } else {
            Obstacle::Capsule { from: c, to: d, radius: r2 }
        };
        let got = fixed_pair(a, b, r1, obstacle);
        let want = seed_segment_segment(&a, &b, &c, &d) - r1 - r2;
        prop_assert!((got.distance - want).abs() < 1e-9, "{} vs {}", got.distance, want);
        check_witnesses(&got, &a, &b, r1, 1e-9);
        prop_assert!((seed_point_segment(&got.witness_obstacle, &c, &d) - r2).abs() < 1e-9);
    }

    #[test]
    fn capsule_plate_matches_closed_form_when_cores_are_apart(
        a in v3(), b in v3(), p in prop::array::uniform3(v3()), r in 0.01..0.2f64, e in 0.001..0.1f64,
    ) {
        let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
        prop_assume!(n.norm() > 0.05);
        let want_core = seed_segment_plate(&a, &b, &p);
        // A segment through the plate is the penetration case, tested apart.
        prop_assume!(want_core > 1e-6);
        let got = fixed_pair(a, b, r, Obstacle::Plate { vertices: p, half_thickness: e });
        let want = want_core - r - e;
        prop_assert!((got.distance - want).abs() < 1e-7, "{} vs {}", got.distance, want);
        check_witnesses(&got, &a, &b, r, 1e-7);
    }

    #[test]
    fn capsule_plate_against_brute_force_sampling(
        a in v3(), b in v3(), p in prop::array::uniform3(v3()), r in 0.01..0.2f64, e in 0.001..0.1f64,
    ) {
        let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
        prop_assume!(n.norm() > 0.05);
        let (k_seg, k_plate) = (300, 60);
        let brute = sampled_min(&segment_samples(&a, &b, k_seg), &plate_samples(&p, k_plate));
        prop_assume!(brute > 0.02);
        let got = fixed_pair(a, b, r, Obstacle::Plate { vertices: p, half_thickness: e });
        // Sampling overestimates by at most half the sample spacings.
        let slack = (b - a).norm() / k_seg as f64 + ((p[1] - p[0]).norm() + (p[2] - p[0]).norm()) / k_plate as f64;
        let core = got.distance + r + e;
        prop_assert!(core <= brute + 1e-12 && core >= brute - slack, "{core} vs sampled {brute} (slack {slack})");
    }

    #[test]
    fn capsule_box_against_brute_force_sampling(
        a in v3(), b in v3(), center in v3(), h in (0.05..0.5f64, 0.05..0.5f64, 0.05..0.5f64),
        rpy in prop::array::uniform3(-3.0..3.0f64), r in 0.01..0.2f64,
    ) {
        let half = V::new(h.0, h.1, h.2);
        let rot = Obstacle::box_rotation(rpy);
        let k = 24;
        let mut surface = Vec::new();
        for axis in 0..3 {
            for sign in [-1.0, 1.0] {
                for i in 0..=k {
                    for j in 0..=k {
                        let (u, v) = (2.0 * i as f64 / k as f64 - 1.0, 2.0 * j as f64 / k as f64 - 1.0);
                        let mut local = V::zeros();
                        local[axis] = sign * half[axis];
                        local[(axis + 1) % 3] = u * half[(axis + 1) % 3];
                        local[(axis + 2) % 3] = v * half[(axis + 2) % 3];
                        surface.push(center + rot * local);
                    }
                }
            }
        }
        let segment = segment_samples(&a, &b, 200);
        let brute = sampled_min(&segment, &surface);
        let inside = segment.iter().any(|x| {
            let l = rot.transpose() * (x - center);
            (0..3).all(|i| l[i].abs() < half[i])
        });
        prop_assume!(!inside && brute > 0.02);
        let got = fixed_pair(a, b, r, Obstacle::Box { center, half_extents: half, rpy });
        let slack = (b - a).norm() / 200.0 + 2.0 * half.norm() / k as f64;
        let core = got.distance + r;
        prop_assert!(core <= brute + 1e-9 && core >= brute - slack, "{core} vs sampled {brute}");
        check_witnesses(&got, &a, &b, r, 1e-7);
    }

    #[test]
    fn planar_link_against_polygon_matches_separating_axis_oracle(
        a in (-2.0..2.0f64, -2.0..2.0f64), b in (-2.0..2.0f64, -2.0..2.0f64),
        cx in -1.0..1.0f64, cy in -1.0..1.0f64, w in 0.2..1.0f64, hgt in 0.2..1.0f64, r in 0.0..0.2f64,
    ) {
        let verts = [[cx, cy], [cx + w, cy], [cx + w, cy + hgt], [cx, cy + hgt]];
        let poly = Polygon::new("p", &verts).unwrap();
        let want = poly.signed_distance_to_segment(&Vector2::new(a.0, a.1), &Vector2::new(b.0, b.1)) - r;
        let got = fixed_pair(V::new(a.0, a.1, 0.0), V::new(b.0, b.1, 0.0), r, Obstacle::Polygon(poly));
        prop_assert!((got.distance - want).abs() < 1e-7, "{} vs {}", got.distance, want);
        prop_assert!(got.normal.z.abs() < 1e-9, "normal leaves the plane: {:?}", got.normal);
    }
}

/// Penetration depth of a segment crossing the plate perpendicularly: the
/// shortest escape is through the nearer face or sideways past the nearest
/// edge (the core's Minkowski difference is a prism).
#[test]
fn segment_through_plate_has_the_prism_depth() {
    let p = [
        V::new(0.0, 0.0, 0.0),
        V::new(1.0, 0.0, 0.0),
        V::new(0.0, 0.6, 0.0),
    ];
    let (r, e) = (0.05, 0.01);
    for (x, y, below, above) in [
        (0.5, 0.3, 0.2, 0.5),  // face escape: 0.2 down
        (0.1, 0.3, 0.4, 0.5),  // edge escape: 0.1 sideways
        (0.5, 0.05, 0.3, 0.3), // edge escape: 0.05 sideways
        (0.8, 0.4, 0.15, 0.9), // face: 0.15 (edges 0.2 away)
    ] {
        let got = fixed_pair(
            V::new(x, y, -below),
            V::new(x, y, above),
            r,
            Obstacle::Plate {
                vertices: p,
                half_thickness: e,
            },
        );
        let depth = [below, above, x, 1.0 - x, y, 0.6 - y]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        assert!(
            (got.distance - (-depth - r - e)).abs() < 1e-7,
            "at ({x}, {y}): {} vs {}",
            got.distance,
            -depth - r - e
        );
    }
}

/// Seed Figure 8: both end points project inside the quad but lie on
/// opposite sides of it, and the segment passes outside the quad: the
/// end-point projections are not the distance, an edge is.
#[test]
fn plate_figure8_opposite_sides_uses_the_edge() {
    let p = [
        V::new(0.0, 0.0, 0.0),
        V::new(1.0, 0.0, 0.0),
        V::new(0.0, 1.0, 0.0),
    ];
    // From above near one corner to below near the opposite corner, slanted
    // so that it crosses the plane z = 0 outside the quad (x = 1.2).
    let (a, b) = (V::new(0.9, 0.5, 0.3), V::new(1.3, 0.5, -0.1));
    let core = seed_segment_plate(&a, &b, &p);
    let got = fixed_pair(
        a,
        b,
        0.02,
        Obstacle::Plate {
            vertices: p,
            half_thickness: 0.01,
        },
    );
    // The crossing point (1.2, 0.5, 0) is 0.2 from the edge x = 1: the
    // closest points are the edge and the segment, at 0.2·sin(45°).
    let want_core = 0.2 * std::f64::consts::FRAC_1_SQRT_2;
    assert!((core - want_core).abs() < 1e-12, "oracle {core}");
    assert!(
        (got.distance - (want_core - 0.03)).abs() < 1e-9,
        "{}",
        got.distance
    );
    // The apparently correct answer, end point a's projection (0.3), is not it.
    assert!(got.distance < 0.3 - 0.03 - 0.1);
}

/// Seed Figure 8, other case: the segment crosses the edge region (one end
/// projects inside, the other outside) without touching the plate.
#[test]
fn plate_segment_across_edge_region() {
    let p = [
        V::new(0.0, 0.0, 0.0),
        V::new(1.0, 0.0, 0.0),
        V::new(0.0, 1.0, 0.0),
    ];
    let (a, b) = (V::new(0.8, 0.5, 0.4), V::new(1.5, 0.5, 0.05));
    let core = seed_segment_plate(&a, &b, &p);
    let got = fixed_pair(
        a,
        b,
        0.01,
        Obstacle::Plate {
            vertices: p,
            half_thickness: 0.005,
        },
    );
    assert!(
        (got.distance - (core - 0.015)).abs() < 1e-9,
        "{} vs {}",
        got.distance,
        core - 0.015
    );
    // Closest point is the edge x = 1 against the segment (its z there is 0.3).
    assert!(
        (core - 0.3 * (0.35f64).atan2(0.7).cos()).abs() < 1e-9,
        "oracle {core}"
    );
}

/// Distance from `x` to the flat parallelogram `P1, P2, P2 + P3 − P1, P3`
/// (the plate's core), by its own closed form: the projection when it
/// falls inside, else the nearest edge.
pub(crate) fn point_parallelogram(x: &V, p: &[V; 3]) -> f64 {
    let (u, v) = (p[1] - p[0], p[2] - p[0]);
    let n = u.cross(&v).normalize();
    let h = (x - p[0]).dot(&n);
    let q = x - n * h - p[0];
    // Coordinates of the projection in the (u, v) basis.
    let (uu, uv, vv) = (u.dot(&u), u.dot(&v), v.dot(&v));
    let det = uu * vv - uv * uv;
    let (qu, qv) = (q.dot(&u), q.dot(&v));
    let (s, t) = ((vv * qu - uv * qv) / det, (uu * qv - uv * qu) / det);
    if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
        return h.abs();
    }
    let c = [p[0], p[1], p[1] + p[2] - p[0], p[2]];
    (0..4)
        .map(|i| seed_point_segment(x, &c[i], &c[(i + 1) % 4]))
        .fold(f64::INFINITY, f64::min)
}

/// A segment lying in the plate's plane and meeting the parallelogram: the
/// cores overlap in a flat set, so the shortest escape is along the plate's
/// normal, by the two radii. EPA, which needs the Minkowski difference to
/// have a volume, answered a zero normal with witnesses at the origin here
/// (the plate in the plane x = 0).
#[test]
fn segment_lying_flat_in_a_plate_escapes_along_the_plate_normal() {
    // Points of a plate's plane are o + α·u + β·v: a tilted 0.8 m × 0.5 m
    // plate, one in the plane x = 0 (where EPA answered a zero normal) and
    // the benchmark's floor.
    let plates = [
        (
            V::new(0.1, -0.2, 0.3),
            V::new(0.0, 0.48, 0.64),
            V::new(0.5, 0.0, 0.0),
        ),
        (V::zeros(), V::y(), V::z()),
        (
            V::new(-0.8, -0.8, -0.05),
            V::new(1.6, 0.0, 0.0),
            V::new(0.0, 1.6, 0.0),
        ),
    ];
    let (r, e) = (0.05, 0.01);
    for (o, u, v) in plates {
        let n = u.cross(&v).normalize();
        let p = [o, o + u, o + v];
        let at = |alpha: f64, beta: f64| o + u * alpha + v * beta;
        for (a, b) in [
            (at(0.2, 0.5), at(0.8, 0.5)),  // inside
            (at(-0.5, 0.3), at(0.5, 0.6)), // across one edge
            (at(-0.5, 0.5), at(1.5, 0.4)), // across two edges, both ends outside
            (at(1.2, -0.3), at(0.5, 0.5)), // across a corner region
            (at(0.4, 0.4), at(0.4, 0.4)),  // a point (zero-length segment)
            (at(0.0, 0.2), at(0.0, 0.9)),  // along an edge
        ] {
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
                (got.distance + r + e).abs() < 1e-12,
                "{a:?}–{b:?}: {} vs {}",
                got.distance,
                -r - e
            );
            assert!(
                (got.normal.dot(&n).abs() - 1.0).abs() < 1e-12,
                "{a:?}–{b:?}: normal {:?} is not the plate's ±{n:?}",
                got.normal
            );
            check_witnesses(&got, &a, &b, r, 1e-12);
            let on_plate = point_parallelogram(&got.witness_obstacle, &p);
            assert!(
                (on_plate - e).abs() < 1e-12,
                "{a:?}–{b:?}: obstacle witness {on_plate} from the core, not {e}"
            );
        }
    }
}

#[test]
fn touching_is_not_colliding_but_overlap_is() {
    let model = fixed_base();
    let probe = LinkCapsule {
        name: "probe".into(),
        body: 0,
        from: V::zeros(),
        to: V::new(1.0, 0.0, 0.0),
        radius: 0.1,
    };
    let mut data = Data::new(&model);
    for (gap, colliding) in [(0.0, false), (-5e-10, false), (-1e-6, true), (1e-6, false)] {
        let sphere = Obstacle::Sphere {
            center: V::new(0.5, 0.3 + gap, 0.0),
            radius: 0.2,
        };
        let scene =
            Scene::with_link_segments(&model, std::slice::from_ref(&probe), &[sphere]).unwrap();
        assert_eq!(
            in_collision(&model, &mut data, &scene, &[]).unwrap(),
            colliding,
            "gap {gap}"
        );
    }
}

// ---------------------------------------------------------------------------
// The PUMA: gradients, pair order, early stop, motions.
// ---------------------------------------------------------------------------

fn puma_q() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-2.5..2.5f64, 6)
}

#[test]
fn pairs_are_capsules_in_model_order_then_obstacles_in_file_order() {
    let model = Model::puma560();
    let obstacles = mixed_obstacles();
    let scene = Scene::new(&model, &obstacles).unwrap();
    let names: Vec<&str> = scene.parts().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        ["column", "upper_arm", "elbow_stub", "forearm", "tool"]
    );
    let mut data = Data::new(&model);
    let mut out = Clearances::new(&scene);
    clearance(
        &model,
        &mut data,
        &scene,
        &[0.1, 0.7, -2.9, 0.2, 0.5, 0.0],
        &mut out,
    )
    .unwrap();
    assert_eq!(out.pairs.len(), 50);
    for (k, c) in out.pairs.iter().enumerate() {
        assert_eq!((c.part, c.obstacle), (k / 10, k % 10));
        assert_eq!(scene.pair(k), (c.part, c.obstacle));
    }
    // The full query and the early-stopping one agree on the minimum.
    let min = min_clearance(
        &model,
        &mut data,
        &scene,
        &[0.1, 0.7, -2.9, 0.2, 0.5, 0.0],
        f64::NEG_INFINITY,
    )
    .unwrap()
    .unwrap();
    assert_eq!(min.distance, out.min_distance());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    #[test]
    fn clearance_gradient_matches_central_differences(q in puma_q()) {
        let model = Model::puma560();
        let scene = Scene::new(&model, &mixed_obstacles()).unwrap();
        let mut data = Data::new(&model);
        let mut out = Clearances::new(&scene);
        clearance(&model, &mut data, &scene, &q, &mut out).unwrap();
        let (mut plus, mut minus) = (Clearances::new(&scene), Clearances::new(&scene));
        let h = 1e-6;
        for j in 0..6 {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[j] += h;
            qm[j] -= h;
            clearance(&model, &mut data, &scene, &qp, &mut plus).unwrap();
            clearance(&model, &mut data, &scene, &qm, &mut minus).unwrap();
            for k in 0..out.pairs.len() {
                // Away from non-smooth points: skip pairs whose closest
                // features jump within the stencil (the normal turns).
                let turn = (plus.pairs[k].normal - minus.pairs[k].normal).norm();
                if turn > 1e-3 || out.pairs[k].distance < -0.05 {
                    continue;
                }
                let fd = (plus.pairs[k].distance - minus.pairs[k].distance) / (2.0 * h);
                let g = out.gradient[(k, j)];
                prop_assert!((fd - g).abs() < 1e-5 * (1.0 + g.abs()),
                    "pair {k} joint {j}: gradient {g} vs finite difference {fd} (d = {})", out.pairs[k].distance);
            }
        }
    }

    #[test]
    fn penetrating_sphere_gradient_matches_closed_form_differences(q in puma_q()) {
        // A sphere centred 0.03 m off the forearm's axis midpoint:
        // always penetrating; the closed form is differentiable there.
        let model = Model::puma560();
        let mut data = Data::new(&model);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let forearm = &model.capsules[3];
        let pose = &data.body_poses[forearm.body];
        let (fa, fb) = (pose.transform_point(&forearm.from), pose.transform_point(&forearm.to));
        // 0.03 m off the axis, normal to it (on the axis the distance has a kink).
        let axis = (fb - fa).normalize();
        let off = if axis.cross(&V::z()).norm() > 0.5 { axis.cross(&V::z()) } else { axis.cross(&V::x()) };
        let center = (fa + fb) * 0.5 + off.normalize() * 0.03;
        let scene = Scene::new(&model, &[Obstacle::Sphere { center, radius: 0.05 }]).unwrap();
        let mut out = Clearances::new(&scene);
        clearance(&model, &mut data, &scene, &q, &mut out).unwrap();
        let k = 3; // forearm × sphere
        prop_assert!(out.pairs[k].distance < 0.0);
        let closed = |q: &[f64], data: &mut Data| {
            forward_kinematics(&model, data, q).unwrap();
            let a = data.body_poses[forearm.body].transform_point(&forearm.from);
            let b = data.body_poses[forearm.body].transform_point(&forearm.to);
            seed_point_segment(&center, &a, &b) - forearm.radius - 0.05
        };
        prop_assert!((closed(&q, &mut data) - out.pairs[k].distance).abs() < 1e-9);
        for j in 0..6 {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[j] += 1e-6;
            qm[j] -= 1e-6;
            let fd = (closed(&qp, &mut data) - closed(&qm, &mut data)) / 2e-6;
            prop_assert!((fd - out.gradient[(k, j)]).abs() < 1e-6, "joint {j}: {} vs {fd}", out.gradient[(k, j)]);
        }
    }

    #[test]
    fn motion_minimum_is_within_tolerance_of_dense_sampling(q0 in puma_q(), q1 in puma_q(), cubic in any::<bool>()) {
        let model = Model::puma560();
        let scene = Scene::new(&model, &mixed_obstacles()).unwrap();
        let mut data = Data::new(&model);
        let profile = if cubic { MotionProfile::Cubic } else { MotionProfile::Straight };
        let options = MotionOptions { tolerance: 1e-3, ..Default::default() };
        let got = motion_clearance(&model, &mut data, &scene, &q0, &q1, profile, &options).unwrap();
        prop_assert!(got.complete);
        let mut dense = f64::INFINITY;
        for i in 0..=400 {
            let s = i as f64 / 400.0;
            let h = profile.shape(s);
            let q: Vec<f64> = q0.iter().zip(&q1).map(|(a, b)| a + (b - a) * h).collect();
            dense = dense.min(min_clearance(&model, &mut data, &scene, &q, f64::NEG_INFINITY).unwrap().unwrap().distance);
        }
        // The reported minimum is a true clearance (≥ the true minimum) and the
        // true minimum is at most `tolerance` below it.
        prop_assert!(dense >= got.distance - options.tolerance - 1e-12, "dense {dense} vs reported {}", got.distance);
        // Re-evaluating at the reported s gives the reported value.
        let h = profile.shape(got.s);
        let q: Vec<f64> = q0.iter().zip(&q1).map(|(a, b)| a + (b - a) * h).collect();
        let at = min_clearance(&model, &mut data, &scene, &q, f64::NEG_INFINITY).unwrap().unwrap().distance;
        prop_assert!((at - got.distance).abs() < 1e-9);
    }
}

/// A 10 cm × 10 cm plate, 4 mm thick, across the path of the PUMA's
/// forearm centre at `qm` when the arm moves along `dq`.
fn thin_plate_across_the_forearm(model: &Model, qm: &[f64], dq: &[f64]) -> Obstacle {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, qm).unwrap();
    let forearm = &model.capsules[3];
    let pose = &data.body_poses[forearm.body];
    let (a, b) = (
        pose.transform_point(&forearm.from),
        pose.transform_point(&forearm.to),
    );
    let centre = (a + b) * 0.5;
    let axis = (b - a).normalize();
    // The direction the forearm centre moves in: ∂p/∂q · Δq.
    let mut jac = Matrix3xX::zeros(6);
    point_jacobian(model, &data, forearm.body, &centre, &mut jac).unwrap();
    let motion = (&jac * nalgebra::DVector::from_column_slice(dq)).normalize();
    let side = motion.cross(&axis).normalize();
    let along = side.cross(&motion);
    let p1 = centre - along * 0.05 - side * 0.05;
    Obstacle::Plate {
        vertices: [p1, p1 + along * 0.1, p1 + side * 0.1],
        half_thickness: 0.002,
    }
}

/// A PUMA forearm sweeping through a thin plate: both end poses are clear,
/// the motion is not, and conservative advancement finds it.
#[test]
fn motion_clearance_finds_a_thin_plate_that_both_end_poses_miss() {
    let model = Model::puma560();
    let mut data = Data::new(&model);
    let q0 = vec![-0.6, 0.6, -2.9, 0.0, 0.5, 0.0];
    let q1 = vec![0.6, 0.6, -2.9, 0.0, 0.5, 0.0];
    let qm: Vec<f64> = q0.iter().zip(&q1).map(|(a, b)| 0.5 * (a + b)).collect();
    let dq: Vec<f64> = q0.iter().zip(&q1).map(|(a, b)| b - a).collect();
    let plate = thin_plate_across_the_forearm(&model, &qm, &dq);
    let scene = Scene::new(&model, &[plate]).unwrap();
    assert!(!in_collision(&model, &mut data, &scene, &q0).unwrap());
    assert!(!in_collision(&model, &mut data, &scene, &q1).unwrap());
    // A coarse check of both ends and the quarter points also misses nothing…
    let got = motion_clearance(
        &model,
        &mut data,
        &scene,
        &q0,
        &q1,
        MotionProfile::Cubic,
        &MotionOptions::default(),
    )
    .unwrap();
    assert!(got.distance < -0.05, "min clearance {}", got.distance);
    assert!((got.s - 0.5).abs() < 0.05, "at s = {}", got.s);
    assert_eq!(got.pair.unwrap().part, 3, "the forearm hits it");
    // …and a feasibility check stops at the first collision it sees.
    let stop = motion_clearance(
        &model,
        &mut data,
        &scene,
        &q0,
        &q1,
        MotionProfile::Cubic,
        &MotionOptions {
            stop_below: 0.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(stop.distance < 0.0 && !stop.complete && stop.poses <= got.poses);
}

/// A spline piece that leaves a pose and comes back to it (end velocities
/// of opposite signs) through a thin plate: the rest-to-rest check between
/// its equal end points sees nothing, the piece check finds the plate.
#[test]
fn piece_clearance_finds_a_thin_plate_on_an_excursion_that_returns() {
    let model = Model::puma560();
    let mut data = Data::new(&model);
    let q0 = [-0.6, 0.6, -2.9, 0.0, 0.5, 0.0];
    // Δ = 0, v0 = −v1 = V: q1(s) = q0 + V·h·s(1 − s), at its peak q0 + V·h/4 = 0.
    let (v0, v1) = (
        [2.4, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-2.4, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    let qm = [0.0, 0.6, -2.9, 0.0, 0.5, 0.0];
    let plate = thin_plate_across_the_forearm(&model, &qm, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let scene = Scene::new(&model, &[plate]).unwrap();
    let options = MotionOptions::default();
    let still = motion_clearance(
        &model,
        &mut data,
        &scene,
        &q0,
        &q0,
        MotionProfile::Cubic,
        &options,
    )
    .unwrap();
    assert!(still.distance > 0.0);
    let piece = SplinePiece::new(&q0, &v0, &q0, &v1, 1.0).unwrap();
    let got = piece_clearance(&model, &mut data, &scene, &piece, &options).unwrap();
    assert!(
        got.complete && got.distance < -0.05,
        "min clearance {}",
        got.distance
    );
    assert!((got.s - 0.5).abs() < 0.05, "at s = {}", got.s);
    assert_eq!(got.pair.unwrap().part, 3, "the forearm hits it");
}

/// Random spline pieces (`Δ` and the end velocities scaled by the duration)
/// of the PUMA among mixed obstacles.
fn puma_piece() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, f64)> {
    (
        puma_q(),
        puma_q(),
        prop::collection::vec(-3.0..3.0f64, 6),
        prop::collection::vec(-3.0..3.0f64, 6),
        0.2..2.0f64,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn piece_minimum_is_within_tolerance_of_dense_sampling(
        (q0, q1, v0, v1, h) in puma_piece(), at_rest in any::<bool>(),
    ) {
        let model = Model::puma560();
        let scene = Scene::new(&model, &mixed_obstacles()).unwrap();
        let mut data = Data::new(&model);
        let zero = vec![0.0; 6];
        let (v0, v1) = if at_rest { (&zero, &zero) } else { (&v0, &v1) };
        let piece = SplinePiece::new(&q0, v0, &q1, v1, h).unwrap();
        let options = MotionOptions { tolerance: 1e-3, ..Default::default() };
        let got = piece_clearance(&model, &mut data, &scene, &piece, &options).unwrap();
        prop_assert!(got.complete);
        let (mut q, mut qd, mut qdd) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
        let mut at = |s: f64, data: &mut Data| {
            piece.sample(s, &mut q, &mut qd, &mut qdd).unwrap();
            min_clearance(&model, data, &scene, &q, f64::NEG_INFINITY).unwrap().unwrap().distance
        };
        let dense = (0..=400).map(|i| at(i as f64 / 400.0, &mut data)).fold(f64::INFINITY, f64::min);
        // The reported minimum is a true clearance, the true one at most `tolerance` below it.
        prop_assert!(dense >= got.distance - options.tolerance - 1e-12, "dense {dense} vs reported {}", got.distance);
        prop_assert!((at(got.s, &mut data) - got.distance).abs() < 1e-9);
        if at_rest {
            // The same motion as the rest-to-rest cubic: both within `tolerance` of its minimum.
            let cubic = motion_clearance(&model, &mut data, &scene, &q0, &q1, MotionProfile::Cubic, &options).unwrap();
            prop_assert!((cubic.distance - got.distance).abs() <= options.tolerance + 1e-12);
        }
    }
}

// ---------------------------------------------------------------------------
// Bad input.
// ---------------------------------------------------------------------------

fn scene_error(obstacle: Obstacle) -> Error {
    Scene::new(&Model::puma560(), &[obstacle]).unwrap_err()
}

fn names(e: &Error, field: &str) {
    assert!(e.to_string().contains(field), "'{e}' does not name {field}");
}

#[test]
fn bad_obstacles_are_rejected_naming_the_field() {
    let c = V::new(0.5, 0.0, 0.5);
    for radius in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        names(
            &scene_error(Obstacle::Sphere { center: c, radius }),
            "obstacle[0].radius",
        );
        names(
            &scene_error(Obstacle::Capsule {
                from: c,
                to: V::zeros(),
                radius,
            }),
            "obstacle[0].radius",
        );
        names(
            &scene_error(Obstacle::Cylinder {
                from: c,
                to: V::zeros(),
                radius,
            }),
            "obstacle[0].radius",
        );
    }
    names(
        &scene_error(Obstacle::Sphere {
            center: V::new(f64::NAN, 0.0, 0.0),
            radius: 0.1,
        }),
        "obstacle[0].center[0]",
    );
    for e in [0.0, -0.01, f64::NAN] {
        names(
            &scene_error(Obstacle::Plate {
                vertices: [V::zeros(), V::x(), V::y()],
                half_thickness: e,
            }),
            "obstacle[0].half_thickness",
        );
    }
    // Collinear and coincident vertices span no plate.
    for vertices in [
        [V::zeros(), V::x(), V::x() * 2.0],
        [V::zeros(), V::zeros(), V::y()],
        [V::x(); 3],
    ] {
        let e = scene_error(Obstacle::Plate {
            vertices,
            half_thickness: 0.01,
        });
        names(&e, "obstacle[0].vertices");
        names(&e, "collinear");
    }
    names(
        &scene_error(Obstacle::Plate {
            vertices: [V::zeros(), V::new(f64::INFINITY, 0.0, 0.0), V::y()],
            half_thickness: 0.01,
        }),
        "obstacle[0].vertices[1]",
    );
    names(
        &scene_error(Obstacle::Box {
            center: c,
            half_extents: V::new(0.1, 0.0, 0.1),
            rpy: [0.0; 3],
        }),
        "obstacle[0].half_extents[1]",
    );
    names(
        &scene_error(Obstacle::Box {
            center: c,
            half_extents: V::new(0.1, 0.1, 0.1),
            rpy: [0.0, f64::NAN, 0.0],
        }),
        "obstacle[0].rotation",
    );
}

#[test]
fn capsules_on_missing_links_and_bad_radii_are_rejected() {
    let mut model = Model::puma560();
    let capsule = |body, radius| LinkCapsule {
        name: "extra".into(),
        body,
        from: V::zeros(),
        to: V::x(),
        radius,
    };
    names(
        &model.add_capsule(capsule(7, 0.05)).unwrap_err(),
        "capsule 'extra'.link",
    );
    names(
        &model.add_capsule(capsule(2, 0.0)).unwrap_err(),
        "capsule 'extra'.radius",
    );
    names(
        &model.add_capsule(capsule(2, -1.0)).unwrap_err(),
        "capsule 'extra'.radius",
    );
    names(
        &Scene::with_link_segments(&model, &[capsule(9, 0.0)], &[]).unwrap_err(),
        "segment[0] ('extra').link",
    );
    names(
        &Scene::with_link_segments(&model, &[capsule(1, -0.1)], &[]).unwrap_err(),
        "radius",
    );
}

#[test]
fn bad_configurations_are_rejected_naming_the_argument() {
    let model = Model::puma560();
    let scene = Scene::new(&model, &mixed_obstacles()).unwrap();
    let mut data = Data::new(&model);
    let mut out = Clearances::new(&scene);
    names(
        &clearance(&model, &mut data, &scene, &[0.0; 5], &mut out).unwrap_err(),
        "q",
    );
    names(
        &clearance(
            &model,
            &mut data,
            &scene,
            &[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0],
            &mut out,
        )
        .unwrap_err(),
        "q[1]",
    );
    names(
        &in_collision(&model, &mut data, &scene, &[0.0; 7]).unwrap_err(),
        "q",
    );
    let q = [0.0; 6];
    let bad_q1 = [0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0];
    names(
        &motion_clearance(
            &model,
            &mut data,
            &scene,
            &q,
            &bad_q1,
            MotionProfile::Cubic,
            &MotionOptions::default(),
        )
        .unwrap_err(),
        "q1[2]",
    );
    names(
        &motion_clearance(
            &model,
            &mut data,
            &scene,
            &q,
            &q,
            MotionProfile::Cubic,
            &MotionOptions {
                tolerance: 0.0,
                ..Default::default()
            },
        )
        .unwrap_err(),
        "options.tolerance",
    );
    let short = [0.0; 5];
    let piece = SplinePiece::new(&short, &short, &short, &short, 1.0).unwrap();
    names(
        &piece_clearance(&model, &mut data, &scene, &piece, &MotionOptions::default()).unwrap_err(),
        "piece (robot dof)",
    );
    // Output buffers whose gradient was replaced by one of another shape.
    let mut reshaped = Clearances::new(&scene);
    reshaped.gradient = nalgebra::DMatrix::zeros(3, 6);
    names(
        &clearance(&model, &mut data, &scene, &q, &mut reshaped).unwrap_err(),
        "clearances.gradient",
    );
    // A scene built for another robot.
    let planar = Model::planar2r(&Planar2rParams::default()).unwrap();
    let mut planar_data = Data::new(&planar);
    names(
        &in_collision(&planar, &mut planar_data, &scene, &[0.0, 0.0]).unwrap_err(),
        "scene",
    );
}

/// The queries keep each pair's last GJK simplex as the next start. A
/// planar arm's link segments against polygon prisms (the doggett table
/// and box) along a slow sweep, across far jumps and back: the kept-start
/// clearance equals a first query's (fresh buffers) to GJK's tolerance, so
/// a start from the link's earlier pose never leaks into the answer.
#[test]
fn warm_started_polygon_clearance_equals_a_cold_query() {
    let model = Model::planar2r(&Planar2rParams {
        link_radius: 0.1,
        ..Planar2rParams::default()
    })
    .unwrap();
    let obstacles = vec![
        Obstacle::Polygon(
            Polygon::new(
                "table",
                &[[5.0, -1.0], [8.0, -1.0], [8.0, -0.2], [5.0, -0.2]],
            )
            .unwrap(),
        ),
        Obstacle::Polygon(
            Polygon::new("box", &[[5.5, -0.2], [6.5, -0.2], [6.5, 0.6], [5.5, 0.6]]).unwrap(),
        ),
    ];
    let scene = Scene::new(&model, &obstacles).unwrap();
    let mut data = Data::new(&model);
    let mut warm = Clearances::new(&scene);
    let sweep = |k: usize| vec![-1.2 + 0.01 * k as f64, 1.6 - 0.012 * k as f64];
    let jump = |k: usize| vec![1.1 * (1.3 * k as f64).sin(), 2.0 * (0.7 * k as f64).cos()];
    let poses: Vec<Vec<f64>> = (0..150)
        .map(sweep)
        .chain((0..40).map(jump))
        .chain((0..150).map(sweep))
        .collect();
    let (mut compared, mut near) = (0, 0);
    for q in &poses {
        let mut cold = Clearances::new(&scene);
        clearance(&model, &mut data, &scene, q, &mut cold).unwrap();
        clearance(&model, &mut data, &scene, q, &mut warm).unwrap();
        for p in 0..scene.pair_count() {
            let (c, w) = (&cold.pairs[p], &warm.pairs[p]);
            assert!(
                (c.distance - w.distance).abs() <= 1e-9,
                "pair {p} at {q:?}: cold {} warm {}",
                c.distance,
                w.distance
            );
            compared += 1;
            near += usize::from(c.distance < 0.5);
        }
    }
    assert!(compared > 1000 && near > 50, "{compared} {near}");
}
