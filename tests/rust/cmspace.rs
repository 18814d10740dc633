//! Centre-of-mass-space planning (SPEC §5): bang-bang profiles, the CM map
//! and its inverses, joint rates through a singularity, and the minimax
//! planner on the doggett table-and-box scene.

use adjconf::algorithm::{center_of_mass, Data};
use adjconf::cmspace::motion::joint_rates;
use adjconf::cmspace::planner::{strategy_merit, CONTINUITY_TOLERANCE};
use adjconf::cmspace::{
    plan, CmOptions, CmPlan, CmProblem, CmSpace, CmStrategy, GoalParity, Parity,
};
use adjconf::collision::Polygon;
use adjconf::model::{Model, Planar2rParams};
use adjconf::trajectory::bang_bang::{BangBang, BangBangCase};
use adjconf::Error;
use nalgebra::Vector2;
use proptest::prelude::*;
use std::sync::OnceLock;

fn table() -> Polygon {
    Polygon::new(
        "table",
        &[[5.0, -1.0], [8.0, -1.0], [8.0, -0.2], [5.0, -0.2]],
    )
    .unwrap()
}

fn boxed() -> Polygon {
    Polygon::new("box", &[[5.5, -0.2], [6.5, -0.2], [6.5, 0.6], [5.5, 0.6]]).unwrap()
}

/// The doggett scene built from its numbers (see
/// `crates/adjconf-core/data/scenarios/doggett_table.toml`).
fn doggett() -> CmProblem {
    CmProblem {
        params: Planar2rParams::default(),
        obstacles: vec![table(), boxed()],
        start: [-1.04, 1.43],
        goal_point: [6.0, 0.6],
        goal_parity: GoalParity::ElbowUp,
        duration: 1.0,
    }
}

fn doggett_plan() -> &'static CmPlan {
    static PLAN: OnceLock<CmPlan> = OnceLock::new();
    PLAN.get_or_init(|| plan(&doggett(), &CmOptions::default()).unwrap())
}

fn describe(s: &CmStrategy) -> String {
    format!(
        "{:>10} feasible={} F={:.2} N times={:?} switch={:?} via={:?} clr={:.4} reason={:?}",
        s.name(),
        s.feasible,
        s.peak_force,
        s.segment_times,
        s.switch,
        s.via_points,
        s.min_clearance,
        s.reason
    )
}

#[test]
fn doggett_results() {
    let t0 = std::time::Instant::now();
    let p = doggett_plan();
    println!("plan took {:?}", t0.elapsed());
    for s in &p.strategies {
        println!("{}", describe(s));
    }
    assert!(
        p.goal[Parity::ElbowDown.index()].clearance < -0.1,
        "elbow-down goal must be blocked"
    );
    assert!(
        p.goal[Parity::ElbowUp.index()].clearance.abs() < 1e-9,
        "elbow-up goal touches the box"
    );
    assert!(p.strategy("inner").unwrap().feasible);
    assert!(p.strategy("outer").unwrap().feasible);
    assert!(!p.strategy("elbow-down").unwrap().feasible);
    assert!(!p.strategy("elbow-up").unwrap().feasible);
}

// ---------------------------------------------------------------- bang-bang

/// The seed's eqs. (10)–(11) solved with the textbook quadratic formula:
/// `Δv·τ² − 2D·τ + D·T − Δv·T²/2 = 0`, `τ = T − Ts`, root in `[0, T]`, then
/// `a = Δv/(T − 2τ)`. Independent of the library's stable form.
fn seed_quadratic_peak(x0: f64, v0: f64, x1: f64, v1: f64, t: f64) -> Option<f64> {
    let dv = v1 - v0;
    let d = x1 - x0 - v0 * t;
    let (a, b, c) = (dv, -2.0 * d, d * t - dv * t * t / 2.0);
    let disc = b * b - 4.0 * a * c;
    let roots = [
        (-b + disc.sqrt()) / (2.0 * a),
        (-b - disc.sqrt()) / (2.0 * a),
    ];
    let tau = roots.into_iter().find(|r| *r >= 0.0 && *r <= t)?;
    ((t - 2.0 * tau).abs() > 1e-3 * t).then(|| (dv / (t - 2.0 * tau)).abs())
}

proptest! {
    #[test]
    fn bang_bang_meets_boundary_conditions_and_closed_form_peak(
        x0 in -5.0..5.0f64, v0 in -5.0..5.0f64, x1 in -5.0..5.0f64,
        v1 in -5.0..5.0f64, t in 0.1..3.0f64,
    ) {
        let p = BangBang::new(x0, v0, x1, v1, t).unwrap();
        // Integrate the two phases by hand from (a, Ts).
        let (a, ts) = (p.accel(), p.switch_time());
        prop_assert!((0.0..=t).contains(&ts));
        let (xs, vs) = (x0 + v0 * ts + 0.5 * a * ts * ts, v0 + a * ts);
        let r = t - ts;
        let (xe, ve) = (xs + vs * r - 0.5 * a * r * r, vs - a * r);
        let scale = 1.0 + x0.abs() + x1.abs() + (v0.abs() + v1.abs()) * t;
        prop_assert!((xe - x1).abs() < 1e-9 * scale, "x(T) = {xe}, want {x1}");
        prop_assert!((ve - v1).abs() * t < 1e-9 * scale, "v(T) = {ve}, want {v1}");
        prop_assert!((p.position(t) - x1).abs() < 1e-9 * scale);
        // Closed-form peak 2(|E| + R)/T² and the seed's quadratic.
        let dv = v1 - v0;
        let e = x1 - x0 - v0 * t - dv * t / 2.0;
        let closed = 2.0 * (e.abs() + (e * e + dv * dv * t * t / 4.0).sqrt()) / (t * t);
        prop_assert!((p.peak() - closed).abs() <= 1e-9 * (1.0 + closed));
        if dv.abs() > 1e-3 {
            if let Some(seed) = seed_quadratic_peak(x0, v0, x1, v1, t) {
                prop_assert!((p.peak() - seed).abs() <= 1e-6 * (1.0 + seed), "{} vs {seed}", p.peak());
            }
        }
        // The time at a position in between lands on that position.
        let xm = p.position(0.37 * t);
        let tm = p.time_at_position(xm).unwrap();
        prop_assert!(tm <= 0.37 * t + 1e-9);
        prop_assert!((p.position(tm) - xm).abs() < 1e-8 * scale);
    }
}

#[test]
fn bang_bang_case_one_when_one_acceleration_fits() {
    // Seed eq. (3): 2(d − v0·T)/T = v1 − v0.
    let (v0, t, a) = (0.5, 2.0, -0.75);
    let x1 = 1.0 + v0 * t + 0.5 * a * t * t;
    let p = BangBang::new(1.0, v0, x1, v0 + a * t, t).unwrap();
    assert_eq!(p.case(), BangBangCase::Constant);
    assert!((p.accel() - a).abs() < 1e-12);
}

// ---------------------------------------------------------------- CM space

proptest! {
    #[test]
    fn cm_matches_model_and_inverse_round_trips_per_parity(
        t1 in -3.1..3.1f64, t2 in 0.05..3.09f64, up in any::<bool>(),
        m1 in 0.2..2.0f64, m2 in 0.2..2.0f64, lc1 in 0.5..3.5f64, lc2 in 0.5..2.0f64,
    ) {
        let params = Planar2rParams { lengths: [4.0, 2.5], masses: [m1, m2], com: [lc1, lc2], ..Default::default() };
        let Ok(space) = CmSpace::new(&params) else { return Ok(()) };
        let q = [t1, if up { -t2 } else { t2 }];
        let parity = space.parity(q).unwrap();
        prop_assert_eq!(parity, if up { Parity::ElbowUp } else { Parity::ElbowDown });
        // The seed's definition: the elbow lies left of base→end seen from +z.
        let (e, p) = (space.elbow(q), space.end_point(q));
        prop_assert_eq!(p[0] * e[1] - p[1] * e[0] > 0.0, up);
        // c(q) against the rigid-body model's centre of mass.
        let model = Model::planar2r(&params).unwrap();
        let mut data = Data::new(&model);
        let com = center_of_mass(&model, &mut data, &q).unwrap();
        let c = space.cm(q);
        prop_assert!((c[0] - com.x).abs() < 1e-12 && (c[1] - com.y).abs() < 1e-12);
        // Round trip through the inverse of the same parity.
        let back = space.inverse("c", c, parity).unwrap();
        let c2 = space.cm(back);
        prop_assert!((c2[0] - c[0]).abs() < 1e-9 && (c2[1] - c[1]).abs() < 1e-9);
        prop_assert!((back[1] - q[1]).abs() < 1e-7);
        prop_assert!(((back[0] - q[0] + 3.0 * std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-7);
        // The other parity has the same CM and the mirrored elbow.
        let other = space.inverse("c", c, parity.other()).unwrap();
        let c3 = space.cm(other);
        prop_assert!((c3[0] - c[0]).abs() < 1e-9 && (c3[1] - c[1]).abs() < 1e-9);
        prop_assert_eq!(space.parity(other), Some(parity.other()));
    }
}

proptest! {
    #[test]
    fn clearance_skipping_far_polygons_is_the_minimum_over_all_pairs(
        t1 in -3.1..3.1f64, t2 in -3.1..3.1f64,
        dx in -6.0..6.0f64, dy in -6.0..6.0f64,
    ) {
        // The doggett table and box, a copy moved by (dx, dy), and a thin
        // bar: the bounding-circle skips must leave the minimum bit for bit.
        let params = Planar2rParams::default();
        let space = CmSpace::new(&params).unwrap();
        let moved: Vec<[f64; 2]> = [[5.5, -0.2], [6.5, -0.2], [6.5, 0.6], [5.5, 0.6]]
            .iter()
            .map(|v| [v[0] + dx - 6.0, v[1] + dy])
            .collect();
        let obstacles = vec![
            table(),
            boxed(),
            Polygon::new("moved", &moved).unwrap(),
            Polygon::new("bar", &[[-3.0, 2.0], [3.0, 2.0], [3.0, 2.1], [-3.0, 2.1]]).unwrap(),
        ];
        let q = [t1, t2];
        let (o, e, p) = (
            Vector2::zeros(),
            Vector2::from(space.elbow(q)),
            Vector2::from(space.end_point(q)),
        );
        let brute = obstacles
            .iter()
            .flat_map(|poly| {
                [
                    poly.signed_distance_to_segment(&o, &e),
                    poly.signed_distance_to_segment(&e, &p),
                ]
            })
            .fold(f64::INFINITY, f64::min);
        prop_assert_eq!(space.clearance(&obstacles, q).to_bits(), brute.to_bits());
    }
}

#[test]
fn seed_robot_has_the_seed_annulus() {
    let space = CmSpace::new(&Planar2rParams::default()).unwrap();
    assert!((space.l1 - 3.0).abs() < 1e-15 && (space.l2 - 1.0).abs() < 1e-15);
    assert_eq!((space.inner_radius(), space.outer_radius()), (2.0, 4.0));
    // Folded and stretched arms lie on the boundaries.
    let r = |q: [f64; 2]| space.cm(q)[0].hypot(space.cm(q)[1]);
    assert!((r([0.3, std::f64::consts::PI]) - 2.0).abs() < 1e-12);
    assert!((r([0.3, 0.0]) - 4.0).abs() < 1e-12);
}

#[test]
fn joint_rates_match_finite_differences() {
    let space = CmSpace::new(&Planar2rParams::default()).unwrap();
    // A smooth CM curve inside the annulus, elbow-down.
    let c = |t: f64| [3.0 * (0.4 * t).cos() + 0.1 * t * t, 3.0 * (0.4 * t).sin()];
    let q = |t: f64| space.inverse_clamped(c(t), Parity::ElbowDown);
    let (t, h) = (0.7, 1e-4);
    let cd = [
        (c(t + h)[0] - c(t - h)[0]) / (2.0 * h),
        (c(t + h)[1] - c(t - h)[1]) / (2.0 * h),
    ];
    let cdd = [
        (c(t + h)[0] - 2.0 * c(t)[0] + c(t - h)[0]) / (h * h),
        (c(t + h)[1] - 2.0 * c(t)[1] + c(t - h)[1]) / (h * h),
    ];
    let (qd, qdd) = joint_rates(&space, q(t), cd, cdd).unwrap();
    for j in 0..2 {
        let fd = (q(t + h)[j] - q(t - h)[j]) / (2.0 * h);
        let fdd = (q(t + h)[j] - 2.0 * q(t)[j] + q(t - h)[j]) / (h * h);
        assert!((qd[j] - fd).abs() < 1e-6, "qd[{j}] {} vs {fd}", qd[j]);
        assert!((qdd[j] - fdd).abs() < 1e-3, "qdd[{j}] {} vs {fdd}", qdd[j]);
    }
}

#[test]
fn maps_show_the_elbow_down_goal_inside_its_image() {
    let p = doggett_plan();
    let down = p.goal[Parity::ElbowDown.index()];
    // The nearest grid node to the elbow-down goal CM lies in that image.
    let nearest = |v: f64| {
        p.maps
            .x
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - v).abs().total_cmp(&(b.1 - v).abs()))
            .unwrap()
            .0
    };
    assert!(p
        .maps
        .collides(Parity::ElbowDown, nearest(down.cm[0]), nearest(down.cm[1])));
    assert!(p.maps.image_area(Parity::ElbowUp) > 0.1);
    assert!(p.maps.image_area(Parity::ElbowDown) > 0.1);
}

// ------------------------------------------------------------- the planner

#[test]
fn doggett_peak_force_is_mass_times_resampled_peak_acceleration() {
    let p = doggett_plan();
    for s in p.strategies.iter().filter(|s| s.feasible) {
        let path = s.path.as_ref().unwrap();
        // Second differences of the positions only, away from the switches.
        let n = 20_000;
        let h = path.duration() / n as f64;
        let pos = |t: f64| path.state(t).0;
        let mut peak: f64 = 0.0;
        for i in 1..n {
            let t = i as f64 * h;
            let (a, b, c) = (pos(t - h), pos(t), pos(t + h));
            let acc =
                ((a[0] - 2.0 * b[0] + c[0]) / (h * h)).hypot((a[1] - 2.0 * b[1] + c[1]) / (h * h));
            peak = peak.max(acc);
        }
        let m = p.space.total_mass;
        assert!(
            (s.peak_force - m * peak).abs() < 1e-4 * s.peak_force,
            "{}: reported {} N, re-sampled {} N",
            s.name(),
            s.peak_force,
            m * peak
        );
        // The sampled accelerations never exceed it.
        let sampled = s
            .samples
            .cm_acceleration
            .iter()
            .map(|a| a[0].hypot(a[1]))
            .fold(0.0, f64::max);
        assert!(sampled <= s.peak_acceleration * (1.0 + 1e-12));
    }
}

/// Brute force: points along both links must not lie strictly inside a
/// polygon (contact allowed), an independent check of the separating-axis
/// clearance.
fn links_inside(space: &CmSpace, obstacles: &[Polygon], q: [f64; 2]) -> bool {
    let (e, p) = (space.elbow(q), space.end_point(q));
    let shrink = |poly: &Polygon, v: Vector2<f64>| {
        // Inside by more than 1 mm in every edge's normal direction.
        let n = poly.vertices().len();
        (0..n).all(|i| {
            let (a, b) = (poly.vertices()[i], poly.vertices()[(i + 1) % n]);
            let edge = (b - a).normalize();
            edge.x * (v - a).y - edge.y * (v - a).x > 1e-3
        })
    };
    (0..=400).any(|k| {
        let s = k as f64 / 400.0;
        let on1 = Vector2::new(e[0] * s, e[1] * s);
        let on2 = Vector2::new(e[0] + (p[0] - e[0]) * s, e[1] + (p[1] - e[1]) * s);
        obstacles
            .iter()
            .any(|poly| shrink(poly, on1) || shrink(poly, on2))
    })
}

#[test]
fn doggett_paths_are_collision_free_on_a_dense_recheck() {
    let p = doggett_plan();
    let problem = doggett();
    for s in p.strategies.iter().filter(|s| s.feasible) {
        let path = s.path.as_ref().unwrap();
        let n = 3000;
        for i in 0..=n {
            let t = path.duration() * i as f64 / n as f64;
            let (c, _, _) = path.state(t);
            let parity = path.segments[path.segment_at(t)].parity;
            assert!(
                p.space.contains(c),
                "{} leaves the CM space at t = {t}",
                s.name()
            );
            let q = p.space.inverse_clamped(c, parity);
            assert!(
                !links_inside(&p.space, &problem.obstacles, q),
                "{} collides at t = {t}",
                s.name()
            );
            assert!(
                p.space.clearance(&problem.obstacles, q) > -1e-6,
                "{} at t = {t}",
                s.name()
            );
        }
        assert!(s.min_clearance > -1e-9);
    }
}

#[test]
fn doggett_paths_start_and_end_where_asked() {
    let p = doggett_plan();
    let problem = doggett();
    for s in p.strategies.iter().filter(|s| s.feasible) {
        let q0 = s.samples.q[0];
        assert!((q0[0] - problem.start[0]).abs() < 1e-9 && (q0[1] - problem.start[1]).abs() < 1e-9);
        let q1 = *s.samples.q.last().unwrap();
        let end = p.space.end_point(q1);
        assert!(
            (end[0] - 6.0).abs() < 1e-9 && (end[1] - 0.6).abs() < 1e-9,
            "{end:?}"
        );
        assert_eq!(p.space.parity(q1), Some(Parity::ElbowUp));
        for v in [
            s.samples.cm_velocity[0],
            *s.samples.cm_velocity.last().unwrap(),
        ] {
            assert!(v[0].abs() < 1e-9 && v[1].abs() < 1e-9);
        }
        // Tau is finite everywhere.
        assert!(s
            .samples
            .tau
            .iter()
            .all(|t| t[0].is_finite() && t[1].is_finite()));
    }
}

#[test]
fn joint_velocities_stay_finite_through_the_boundary() {
    let p = doggett_plan();
    for name in ["inner", "outer"] {
        let s = p.strategy(name).unwrap();
        let sw = s.switch.unwrap();
        let path = s.path.as_ref().unwrap();
        // Dense samples around the crossing, the crossing itself included.
        let times: Vec<f64> = (-200..=200).map(|i| sw.time + i as f64 * 1e-5).collect();
        let samples = path.sample(&p.space, &times, p.start);
        let bound = samples
            .iter()
            .map(|x| x.joints[1][0].abs().max(x.joints[1][1].abs()))
            .fold(0.0, f64::max);
        assert!(
            bound.is_finite() && bound < 100.0,
            "{name}: |qd| up to {bound}"
        );
        assert!(
            samples[200].singular,
            "{name}: the crossing sample is singular"
        );
        // The parity switches at the crossing.
        assert_ne!(samples[0].parity, samples[400].parity);
        // The joint velocity at the crossing matches one-sided differences of
        // the joint angles (right side: the crossing belongs to the second
        // sub-path).
        let h = 1e-5;
        for j in 0..2 {
            let fd = (samples[201].joints[0][j] - samples[200].joints[0][j]) / h;
            let got = samples[200].joints[1][j];
            assert!(
                (got - fd).abs() < 2e-2 * (1.0 + fd.abs()),
                "{name} qd[{j}] {got} vs {fd}"
            );
            let fd_left = (samples[200].joints[0][j] - samples[199].joints[0][j]) / h;
            assert!(fd_left.abs() < 100.0);
        }
        // Joint accelerations (and so torques) stay of the size they have
        // elsewhere: no numerical spike at the singular instant.
        let far = &s.samples;
        let away = far
            .t
            .iter()
            .zip(&far.qdd)
            .filter(|(t, _)| (**t - sw.time).abs() > 0.02)
            .map(|(_, a)| a[0].abs().max(a[1].abs()))
            .fold(0.0, f64::max);
        let near = samples
            .iter()
            .map(|x| x.joints[2][0].abs().max(x.joints[2][1].abs()))
            .fold(0.0, f64::max);
        assert!(
            near < 5.0 * away,
            "{name}: |qdd| {near} near the crossing, {away} elsewhere"
        );
        // The angles are continuous across the crossing.
        for j in 0..2 {
            assert!((samples[201].joints[0][j] - samples[199].joints[0][j]).abs() < 1e-2);
        }
    }
}

/// The joint velocities on both sides of `C` by one-sided differences of
/// the sampled joint angles, `[before, after]`, with step `h`.
fn one_sided_joint_velocities(p: &CmPlan, s: &CmStrategy, h: f64) -> [[f64; 2]; 2] {
    let t = s.switch.unwrap().time;
    let path = s.path.as_ref().unwrap();
    let q: Vec<[f64; 2]> = path
        .sample(&p.space, &[t - 2.0 * h, t - h, t + h, t + 2.0 * h], p.start)
        .iter()
        .map(|x| x.joints[0])
        .collect();
    // Slopes over [C − 2h, C − h] and [C + h, C + 2h]: within 1.5·h·|q̈| of
    // the one-sided limits, far below the tolerances used.
    let slope = |a: [f64; 2], b: [f64; 2]| [(b[0] - a[0]) / h, (b[1] - a[1]) / h];
    [slope(q[0], q[1]), slope(q[2], q[3])]
}

#[test]
fn joint_velocity_jump_at_the_crossing_is_the_radial_acceleration_jump() {
    // The default bang-bang paths leave the radial CM acceleration free to
    // jump at C, and the closed form θ̇2(C±)² = ‖c‖·r̈(C±)/(L1·L2) turns that
    // into a joint-velocity jump: a property of the path, not of the
    // sampling. After C (right-continuous samples) the sampled motion
    // follows the closed-form limit.
    let p = doggett_plan();
    for name in ["inner", "outer"] {
        let s = p.strategy(name).unwrap();
        let [before, after] = s.crossing_joint_velocities.unwrap();
        let path = s.path.as_ref().unwrap();
        let [(c0, v0, a0), (_, _, a1)] = path.crossing_states().unwrap();
        let r = c0[0].hypot(c0[1]);
        let v2 = v0[0] * v0[0] + v0[1] * v0[1];
        let rdd = [a0, a1].map(|a| (c0[0] * a[0] + c0[1] * a[1] + v2) / r);
        let l12 = p.space.l1 * p.space.l2;
        for (side, w) in [before, after].iter().enumerate() {
            assert!(
                (w[1].abs() - (r * rdd[side].abs() / l12).sqrt()).abs() < 1e-9 * w[1].abs(),
                "{name}: θ̇2 {w:?} vs r̈ {rdd:?}"
            );
        }
        let measured = one_sided_joint_velocities(p, s, 1e-6)[1];
        for j in 0..2 {
            assert!(
                (measured[j] - after[j]).abs() < 1e-3 * (1.0 + after[j].abs()),
                "{name} qd[{j}] after C: {} measured, {} closed form",
                measured[j],
                after[j]
            );
        }
        println!("{name}: r̈ {rdd:?}, q̇ before {before:?}, after {after:?}");
    }
}

#[test]
fn continuous_crossing_makes_joint_velocities_agree_through_the_boundary() {
    let p = plan(
        &doggett(),
        &CmOptions {
            continuous_crossing: true,
            ..CmOptions::default()
        },
    )
    .unwrap();
    for s in &p.strategies {
        println!("{}", describe(s));
    }
    let h = 1e-6;
    // The continuity is one more equality on the refinement: a strategy
    // whose verified points cannot meet it is reported infeasible.
    assert!(p.strategy("inner").unwrap().feasible);
    for name in ["inner", "outer"] {
        let s = p.strategy(name).unwrap();
        if !s.feasible {
            println!("{name}: {:?}", s.reason);
            continue;
        }
        let [before, after] = s.crossing_joint_velocities.unwrap();
        // θ̇2 ∝ √r̈ and r̈ is continuous to CONTINUITY_TOLERANCE (relative),
        // so θ̇2 agrees to half of it; θ̇1 = φ̇ − L2·(L2 + L1·cos θ2)/‖c‖²·θ̇2
        // with φ̇ continuous inherits the same absolute jump times that
        // factor (≤ 1 here). (1 % slack: the tolerance is relative to the
        // larger side.)
        let tol = 0.5 * CONTINUITY_TOLERANCE * after[1].abs() * 1.01;
        for j in 0..2 {
            assert!(
                (before[j] - after[j]).abs() <= tol,
                "{name} qd[{j}]: {} before C, {} after",
                before[j],
                after[j]
            );
        }
        // And the motion on either side follows those limits: one-sided
        // differences of the sampled angles (no switch of the radial
        // acceleration within 2 % of a sub-path of C, so the limit holds
        // over the step; the slopes are within 1.5·h·|q̈| of it).
        let measured = one_sided_joint_velocities(&p, s, h);
        for (side, want) in [before, after].iter().enumerate() {
            for j in 0..2 {
                assert!(
                    (measured[side][j] - want[j]).abs() < 1e-3 * (1.0 + want[j].abs()),
                    "{name} qd[{j}] side {side}: {} measured, {} closed form",
                    measured[side][j],
                    want[j]
                );
            }
        }
    }
}

#[test]
fn minimax_optimum_is_not_improved_by_random_perturbations() {
    let p = doggett_plan();
    let problem = doggett();
    let options = CmOptions::default();
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for name in ["inner", "outer"] {
        let s = p.strategy(name).unwrap();
        let (value, violation) = strategy_merit(
            &problem,
            &options,
            s.kind,
            &s.free_variables,
            &s.optimisation,
        )
        .unwrap()
        .unwrap();
        assert_eq!(violation, 0.0);
        assert!((value - s.peak_acceleration).abs() < 1e-9 * value);
        let mut feasible = 0;
        for scale in [1e-2, 1e-3, 1e-4] {
            for _ in 0..300 {
                let z: Vec<f64> = s
                    .free_variables
                    .iter()
                    .map(|v| v + scale * next() * v.abs().max(0.1))
                    .collect();
                let Some((v, viol)) =
                    strategy_merit(&problem, &options, s.kind, &z, &s.optimisation).unwrap()
                else {
                    continue;
                };
                if viol > 0.0 {
                    continue;
                }
                feasible += 1;
                // Optimal to 5e-3 relative on the sampled rows: the kept
                // point is the best one the dense re-check verified, which
                // may sit a little inside the rows' feasible set.
                assert!(
                    v >= value * (1.0 - 5e-3),
                    "{name}: perturbation improves {value} to {v}"
                );
            }
        }
        assert!(
            feasible >= 5,
            "{name}: only {feasible} feasible perturbations"
        );
    }
}

#[test]
fn doggett_elbow_down_goal_is_blocked_both_boundaries_found() {
    let p = doggett_plan();
    let mut any = doggett();
    any.goal_parity = GoalParity::Any;
    let p_any = plan(
        &any,
        &CmOptions {
            starts: 2,
            budget: 300,
            ..CmOptions::default()
        },
    )
    .unwrap();
    let down = p_any.strategy("elbow-down").unwrap();
    assert!(!down.feasible);
    assert!(
        down.reason.as_ref().unwrap().contains("collides"),
        "{:?}",
        down.reason
    );
    println!("| strategy | feasible | peak force (N) | T_AC / T_CE (s) | C (m) | tangent speed (m/s) | min clearance (m) |");
    for s in &p.strategies {
        match (&s.switch, s.feasible) {
            (Some(sw), true) => println!(
                "| {} | yes | {:.1} | {:.2} / {:.2} | ({:.2}, {:.2}) | {:.1} | {:.3} |",
                s.name(),
                s.peak_force,
                s.segment_times[0],
                s.segment_times[1],
                sw.point[0],
                sw.point[1],
                sw.tangent_speed.abs(),
                s.min_clearance
            ),
            _ => println!(
                "| {} | no: {} | | | | | |",
                s.name(),
                s.reason.clone().unwrap_or_default()
            ),
        }
    }
    for s in &p.strategies {
        println!("{}", describe(s));
    }
    let best = p.best_strategy().unwrap();
    assert!(best.name() == "inner" || best.name() == "outer");
}

// -------------------------------------------------------------- bad input

fn expect_invalid(problem: &CmProblem, field: &str) {
    let err = plan(
        problem,
        &CmOptions {
            starts: 1,
            budget: 50,
            ..CmOptions::default()
        },
    )
    .unwrap_err();
    assert!(
        err.to_string().contains(field),
        "expected '{field}' in: {err}"
    );
}

#[test]
fn bad_input_names_the_field() {
    let mut p = doggett();
    p.start = [f64::NAN, 1.0];
    expect_invalid(&p, "start");
    let mut p = doggett();
    p.duration = -1.0;
    expect_invalid(&p, "duration");
    let mut p = doggett();
    p.duration = f64::INFINITY;
    expect_invalid(&p, "duration");
    // Positive but below the planner's time resolution: an error, not a
    // panic inside the search.
    p.duration = 1e-9;
    expect_invalid(&p, "duration");
    let mut p = doggett();
    p.goal_point = [9.0, 0.0];
    expect_invalid(&p, "goal_point");
    let mut p = doggett();
    p.goal_point = [0.0, f64::NAN];
    expect_invalid(&p, "goal_point");
    let mut p = doggett();
    p.start = [0.0, 0.3]; // the arm lies through the table
    expect_invalid(&p, "start");
    let mut p = doggett();
    p.start = [0.2, 0.0]; // singular
    expect_invalid(&p, "start");
    let mut p = doggett();
    p.params.masses = [0.5, -1.0];
    expect_invalid(&p, "params.masses[1]");
    let mut p = doggett();
    p.params.inertias = Some([0.1, -1.0]);
    expect_invalid(&p, "params.inertias[1]");
    let mut p = doggett();
    p.params.inertias = Some([f64::NAN, 0.1]);
    expect_invalid(&p, "params.inertias");
    let err = plan(
        &doggett(),
        &CmOptions {
            grid: 1,
            ..CmOptions::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(err, Error::InvalidValue { ref what, .. } if what == "options.grid"),
        "{err}"
    );
    // Too large for memory or time: named errors from the planner itself
    // (Rust callers have no binding in front of it), before any map is
    // allocated.
    for (options, field) in [
        (
            CmOptions {
                grid: 1_000_000,
                ..CmOptions::default()
            },
            "options.grid",
        ),
        (
            CmOptions {
                samples: 1_000_000_000,
                ..CmOptions::default()
            },
            "options.samples",
        ),
        (
            CmOptions {
                scan: [100_000, 100_000, 100_000],
                ..CmOptions::default()
            },
            "options.scan",
        ),
    ] {
        let err = plan(&doggett(), &options).unwrap_err();
        assert!(
            matches!(err, Error::InvalidValue { ref what, .. } if what == field),
            "{err}"
        );
    }
    // Inverse outside the annulus.
    let space = CmSpace::new(&Planar2rParams::default()).unwrap();
    assert!(space
        .inverse("c", [0.5, 0.0], Parity::ElbowUp)
        .unwrap_err()
        .to_string()
        .contains("c"));
}

/// A robot whose forearm is longer than its upper arm (l = 2, 4 m): folded,
/// the forearm reaches back past the base, so a box behind the base blocks
/// the inner boundary for every reachable θ1 (boxes above and below the
/// base confine θ1 to about ±56°, a box behind blocks the folded arm for
/// |θ1| < 72°), while the stretched arm (the outer boundary) stays free.
fn blocked_inner() -> CmProblem {
    let poly = |v: &[[f64; 2]]| Polygon::new("obstacle", v).unwrap();
    CmProblem {
        params: Planar2rParams {
            lengths: [2.0, 4.0],
            masses: [0.5, 0.5],
            com: [1.0, 2.0],
            ..Default::default()
        },
        obstacles: vec![
            poly(&[[-1.5, -1.5], [-0.5, -1.5], [-0.5, 1.5], [-1.5, 1.5]]),
            poly(&[[-0.6, 0.9], [0.6, 0.9], [0.6, 1.5], [-0.6, 1.5]]),
            poly(&[[-0.6, -1.5], [0.6, -1.5], [0.6, -0.9], [-0.6, -0.9]]),
        ],
        start: [-0.5, 1.2],
        goal_point: [4.5, -1.5],
        goal_parity: GoalParity::ElbowUp,
        duration: 1.0,
    }
}

#[test]
fn single_map_planner_reports_infeasible_when_inner_boundary_is_blocked() {
    let problem = blocked_inner();
    let two = plan(&problem, &CmOptions::default()).unwrap();
    for s in &two.strategies {
        println!("{}", describe(s));
    }
    let inner = two.strategy("inner").unwrap();
    assert!(!inner.feasible);
    assert!(
        inner
            .reason
            .as_ref()
            .unwrap()
            .contains("inner boundary collides"),
        "{:?}",
        inner.reason
    );
    let outer = two.strategy("outer").unwrap();
    assert!(outer.feasible, "{:?}", outer.reason);
    assert_eq!(two.best_strategy().unwrap().name(), "outer");
    // The same task with one map: nothing is found.
    let one = plan(
        &problem,
        &CmOptions {
            single_map: true,
            ..CmOptions::default()
        },
    )
    .unwrap();
    assert!(one.best.is_none());
    assert!(one.strategies.iter().all(|s| !s.feasible));
}

#[test]
fn single_map_planner_misses_the_doggett_task() {
    let one = plan(
        &doggett(),
        &CmOptions {
            single_map: true,
            starts: 1,
            budget: 100,
            ..CmOptions::default()
        },
    )
    .unwrap();
    assert!(one.best.is_none());
    assert!(one
        .strategy("outer")
        .unwrap()
        .reason
        .as_ref()
        .unwrap()
        .contains("single CM map"));
}

// ------------------------------------------------- realistic joint motion

/// Closed-form inverse dynamics of the planar 2R arm in its plane
/// (textbook Lagrange equations; links are slender rods `I = m·l²/12`
/// about their centres of mass), independent of the library's RNEA.
fn planar_inverse_dynamics(
    p: &Planar2rParams,
    q: [f64; 2],
    qd: [f64; 2],
    qdd: [f64; 2],
) -> [f64; 2] {
    let ([l1, l2], [m1, m2], [c1, c2]) = (p.lengths, p.masses, p.com);
    let (i1, i2) = (m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0);
    let cos2 = q[1].cos();
    let m11 = i1 + i2 + m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * cos2);
    let m12 = i2 + m2 * (c2 * c2 + l1 * c2 * cos2);
    let m22 = i2 + m2 * c2 * c2;
    let h = -m2 * l1 * c2 * q[1].sin();
    [
        m11 * qdd[0] + m12 * qdd[1] + h * qd[1] * qd[1] + 2.0 * h * qd[0] * qd[1],
        m12 * qdd[0] + m22 * qdd[1] - h * qd[0] * qd[0],
    ]
}

#[test]
fn every_reported_torque_is_the_inverse_dynamics_of_its_sample() {
    let p = doggett_plan();
    let params = Planar2rParams::default();
    for s in p.strategies.iter().filter(|s| s.feasible) {
        let sm = &s.samples;
        assert!(sm.t.len() > 100);
        for i in 0..sm.t.len() {
            let want = planar_inverse_dynamics(&params, sm.q[i], sm.qd[i], sm.qdd[i]);
            for j in 0..2 {
                assert!(
                    (sm.tau[i][j] - want[j]).abs() <= 1e-9 * (1.0 + want[j].abs()),
                    "{} t = {}: tau[{j}] {} vs {}",
                    s.name(),
                    sm.t[i],
                    sm.tau[i][j],
                    want[j]
                );
            }
        }
    }
}

/// Distance of a CM point to the nearer singular circle.
fn singular_distance(space: &CmSpace, c: [f64; 2]) -> f64 {
    let r = c[0].hypot(c[1]);
    (r - space.inner_radius()).min(space.outer_radius() - r)
}

#[test]
fn paths_keep_the_singular_margin_away_from_the_crossing() {
    let p = doggett_plan();
    let margin = CmOptions::default().singular_margin;
    for s in p.strategies.iter().filter(|s| s.feasible) {
        let sm = &s.samples;
        let d: Vec<f64> = sm
            .cm
            .iter()
            .map(|&c| singular_distance(&p.space, c))
            .collect();
        // The run of samples within the margin around C (none for a stay).
        let (mut from, mut to) = (d.len(), d.len());
        if let Some(sw) = s.switch {
            let ic = sm.t.iter().position(|&t| t >= sw.time).unwrap();
            assert!(d[ic] < 1e-6, "{}: C lies on the boundary", s.name());
            (from, to) = (ic, ic);
            while from > 0 && d[from - 1] < margin {
                from -= 1;
            }
            while to + 1 < d.len() && d[to + 1] < margin {
                to += 1;
            }
            // That run is the approach to C and the departure from it:
            // the distance falls towards C and rises after it.
            for i in from..ic {
                assert!(
                    d[i] >= d[i + 1] - 1e-9,
                    "{}: dips before C at t = {}",
                    s.name(),
                    sm.t[i]
                );
            }
            for i in ic..to {
                assert!(
                    d[i + 1] >= d[i] - 1e-9,
                    "{}: dips after C at t = {}",
                    s.name(),
                    sm.t[i]
                );
            }
        }
        for (i, di) in d.iter().enumerate() {
            if !(from..=to).contains(&i) {
                assert!(
                    *di >= margin - 1e-6,
                    "{}: {di} m from a singular circle at t = {}",
                    s.name(),
                    sm.t[i]
                );
            }
        }
    }
}

#[test]
fn no_profile_switches_within_a_sampling_step_of_the_crossing() {
    let p = doggett_plan();
    let step = p.duration / (CmOptions::default().samples - 1) as f64;
    for s in p.strategies.iter().filter(|s| s.feasible) {
        let path = s.path.as_ref().unwrap();
        let Some(sw) = s.switch else { continue };
        for seg in &path.segments {
            let mut changes: Vec<f64> = vec![seg.start_time + seg.x.switch_time()];
            for (t0, piece) in &seg.y {
                changes.push(seg.start_time + t0);
                changes.push(seg.start_time + t0 + piece.switch_time());
            }
            for t in changes {
                let gap = (t - sw.time).abs();
                // A change at C itself is the junction (or a profile
                // without switch ending there).
                assert!(
                    gap < 1e-12 || gap >= step * (1.0 - 1e-9),
                    "{}: acceleration changes {gap} s from C",
                    s.name()
                );
            }
        }
    }
}

#[test]
fn plan_is_the_same_on_every_run_and_thread_count() {
    let problem = doggett();
    let options = CmOptions::default();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| plan(&problem, &options).unwrap())
    };
    let same = |one: &CmPlan, other: &CmPlan| {
        for (a, b) in one.strategies.iter().zip(&other.strategies) {
            assert_eq!(a.feasible, b.feasible, "{}", a.name());
            assert_eq!(a.free_variables, b.free_variables, "{}", a.name());
            assert_eq!(
                a.peak_force.to_bits(),
                b.peak_force.to_bits(),
                "{}",
                a.name()
            );
            assert_eq!(a.samples, b.samples, "{}", a.name());
            assert_eq!(a.reason, b.reason, "{}", a.name());
        }
        assert_eq!(one.best, other.best);
    };
    let one = run(1);
    same(&one, &run(2));
    same(&one, &run(3));
    same(&one, &plan(&problem, &options).unwrap());
    same(&one, doggett_plan());
}

#[test]
fn torque_limits_hold_at_every_sample() {
    let p = doggett_plan();
    let inner = p.strategy("inner").unwrap();
    let peak =
        |s: &CmStrategy, j: usize| s.samples.tau.iter().map(|t| t[j].abs()).fold(0.0, f64::max);
    // Limits a little above what the unlimited inner path asks: they bind
    // on other grid points, and the result keeps them everywhere.
    let limits = [1.1 * peak(inner, 0), 1.1 * peak(inner, 1)];
    let limited = plan(
        &doggett(),
        &CmOptions {
            torque_limits: Some(limits),
            ..CmOptions::default()
        },
    )
    .unwrap();
    let mut any = false;
    for s in limited.strategies.iter().filter(|s| s.feasible) {
        any = true;
        for (t, tau) in s.samples.t.iter().zip(&s.samples.tau) {
            for j in 0..2 {
                assert!(
                    tau[j].abs() <= limits[j] * (1.0 + 1e-6),
                    "{} t = {t}: |tau[{j}]| {} > {}",
                    s.name(),
                    tau[j].abs(),
                    limits[j]
                );
            }
        }
    }
    assert!(
        any,
        "no strategy meets the limits: {:?}",
        limited
            .strategies
            .iter()
            .map(|s| &s.reason)
            .collect::<Vec<_>>()
    );
    // Limits no path of the family meets: reported, not ignored.
    let tiny = plan(
        &doggett(),
        &CmOptions {
            torque_limits: Some([1e-3, 1e-3]),
            ..CmOptions::default()
        },
    )
    .unwrap();
    assert!(tiny.best.is_none());
    assert!(tiny
        .strategies
        .iter()
        .all(|s| !s.feasible && s.reason.is_some()));
}

#[test]
fn doggett_inner_reaches_the_plain_family_optimum_without_margin() {
    // The plain family holds collision-free paths from 30.182 N (a dense
    // brute force of t_C, C's angle and the tangent speed checked at 200 000
    // instants per sub-path: benches/cmspace_plain_optimum.py, docs/cmspace.md);
    // the planner's family contains it.
    let p = plan(
        &doggett(),
        &CmOptions {
            singular_margin: 0.0,
            ..CmOptions::default()
        },
    )
    .unwrap();
    let inner = p.strategy("inner").unwrap();
    println!("inner without margin: {}", describe(inner));
    assert!(inner.feasible);
    assert!(inner.peak_force <= 30.2, "{}", inner.peak_force);
    let report = inner.search.as_ref().unwrap();
    assert_eq!(report.values[0], CmOptions::default().scan[0]);
    assert!(report.checked >= 1 && report.grid_peak_force >= inner.peak_force - 1e-9);
}

#[test]
fn planar2r_tau_max_in_robot_sets_the_joint_torque_limits() {
    let toml = include_str!("../../crates/adjconf-core/data/scenarios/doggett_table.toml").replace(
        "com = [2.0, 2.0]",
        "com = [2.0, 2.0]\ntau_max = [400.0, 150.0]",
    );
    let scenario = adjconf::scenario::Scenario::from_toml_str(&toml, None).unwrap();
    let limits: Vec<[f64; 2]> = scenario
        .model
        .joints
        .iter()
        .map(|j| j.torque_limits)
        .collect();
    assert_eq!(limits, vec![[-400.0, 400.0], [-150.0, 150.0]]);
}

#[test]
fn a_cancelled_cm_plan_ends_with_cancelled_not_a_result() {
    use adjconf::cancel::Cancel;
    use adjconf::cmspace::plan_cancellable;
    let options = CmOptions::default();
    // Set before the call: stopped at the first poll.
    let cancelled = Cancel::new();
    cancelled.cancel();
    let r = plan_cancellable(&doggett(), &options, &cancelled);
    assert!(matches!(r, Err(Error::Cancelled { .. })), "{r:?}");
    // Set from another thread while the search runs (the doggett plan
    // takes about a second of CPU): the call still ends with Cancelled.
    let cancel = Cancel::new();
    let trigger = cancel.clone();
    let setter = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(100));
        trigger.cancel();
    });
    let r = plan_cancellable(&doggett(), &options, &cancel);
    setter.join().unwrap();
    assert!(matches!(r, Err(Error::Cancelled { .. })), "{r:?}");
}

/// The doggett benchmark's peaks against those recorded before the
/// planner's files were split and sped up (`tests/data/cmspace_baseline.json`):
/// the same strategies feasible, the same best, and no peak higher than
/// recorded by more than 1e-6 relative (round-off of a reordered sum). A
/// lower peak is a better optimum of the same family and is allowed; it is
/// printed so that the change is seen and documented.
#[test]
fn doggett_peaks_are_no_worse_than_recorded() {
    let recorded: serde_json::Value =
        serde_json::from_str(include_str!("../data/cmspace_baseline.json")).unwrap();
    let margin0 = plan(
        &doggett(),
        &CmOptions {
            singular_margin: 0.0,
            ..CmOptions::default()
        },
    )
    .unwrap();
    for (label, result) in [("default", doggett_plan()), ("singular_margin_0", &margin0)] {
        let expected = &recorded[label];
        let best = result.best.map(|i| result.strategies[i].name());
        assert_eq!(best, expected["best"].as_str(), "{label}: best strategy");
        for s in &result.strategies {
            let name = s.name();
            match expected[name].as_f64() {
                None => assert!(
                    !s.feasible,
                    "{label} {name}: recorded infeasible, now feasible"
                ),
                Some(peak) => {
                    assert!(
                        s.feasible,
                        "{label} {name}: recorded {peak} N, now {:?}",
                        s.reason
                    );
                    assert!(
                        s.peak_force <= peak * (1.0 + 1e-6),
                        "{label} {name}: {} N, recorded {peak} N",
                        s.peak_force
                    );
                    if s.peak_force < peak * (1.0 - 1e-6) {
                        println!(
                            "{label} {name}: {} N, better than the recorded {peak} N",
                            s.peak_force
                        );
                    }
                }
            }
        }
    }
}
