//! Self-collision: the pairs of the robot's own parts, against Pinocchio +
//! coal hull distances (tests/data/self_collision.json), folded arms
//! detected, adjacent and SRDF-disabled pairs skipped, gradients.

use crate::common::{
    check_clearance_gradient, fixture, panda_obstacles, robot_path, ur5_self_colliding_pose, vec_of,
};
use adjconf::algorithm::Data;
use adjconf::collision::{clearance, in_collision, Clearances, Scene};
use adjconf::model::{part_link, Model, UrdfOptions};

fn pair_names(scene: &Scene) -> Vec<(String, String)> {
    scene
        .self_pairs()
        .iter()
        .map(|&(a, b)| (scene.parts()[a].name.clone(), scene.parts()[b].name.clone()))
        .collect()
}

fn find(scene: &Scene, a: &str, b: &str) -> Option<usize> {
    pair_names(scene)
        .iter()
        .position(|(x, y)| (x == a && y == b) || (x == b && y == a))
}

fn check_robot(model: &Model, cases: &serde_json::Value) -> (usize, usize) {
    let scene = Scene::new(model, &[]).unwrap();
    let sc = model.self_collision.as_ref().unwrap();
    let mut data = Data::new(model);
    let mut out = Clearances::new(&scene);
    let (mut compared, mut folded) = (0, 0);
    for case in cases.as_array().unwrap() {
        let q = vec_of(&case["q"]);
        clearance(model, &mut data, &scene, &q, &mut out).unwrap();
        let mut any_enabled_hit = false;
        for p in case["pairs"].as_array().unwrap() {
            let (a, b) = (p["a"].as_str().unwrap(), p["b"].as_str().unwrap());
            let bodies = |n: &str| scene.parts().iter().find(|x| x.name == n).unwrap().body;
            let adjacent = bodies(a).abs_diff(bodies(b)) <= 1;
            let disabled = sc.is_disabled(part_link(a), part_link(b));
            match find(&scene, a, b) {
                None => assert!(adjacent || disabled, "pair {a}–{b} missing"),
                Some(s) => {
                    assert!(!adjacent && !disabled, "pair {a}–{b} should be skipped");
                    let got = out.pairs[scene.obstacle_pair_count() + s].distance;
                    let want = p["hull_distance"].as_f64().unwrap();
                    assert!(
                        (got - want).abs() < 1e-6,
                        "{a}–{b} at {q:?}: adjconf {got} vs coal {want}"
                    );
                    compared += 1;
                    if p["meshes_collide"].as_bool().unwrap() {
                        // The hulls hold the meshes: colliding meshes mean colliding hulls.
                        assert!(got < 0.0, "{a}–{b}: meshes collide, hull distance {got}");
                        any_enabled_hit = true;
                    }
                }
            }
        }
        if any_enabled_hit {
            assert!(in_collision(model, &mut data, &scene, &q).unwrap());
            folded += 1;
        }
    }
    (compared, folded)
}

#[test]
fn self_collision_distances_match_pinocchio_and_coal() {
    let reference = fixture("self_collision.json");
    let (c_ur5, _) = check_robot(&Model::ur5(), &reference["robots"]["ur5"]);
    let (c_panda, folded) = check_robot(&Model::panda(), &reference["robots"]["panda"]);
    assert!(c_ur5 > 20 && c_panda > 50, "{c_ur5} {c_panda}");
    // A folded Panda (link 1 against link 5) is seen.
    assert!(folded >= 1);
}

#[test]
fn srdf_disabled_and_adjacent_pairs_are_skipped() {
    let with = Model::ur5();
    let scene = Scene::new(&with, &[]).unwrap();
    // UR5 SRDF disables base_link–upper_arm_link (not adjacent: bodies 0 and 2).
    assert!(find(&scene, "base_link#0", "upper_arm_link#0").is_none());
    assert!(find(&scene, "forearm_link#0", "wrist_1_link#0").is_none()); // adjacent
                                                                         // Without the SRDF the pair is checked.
    let without = Model::from_urdf_file(
        &robot_path("ur5.urdf"),
        &UrdfOptions {
            tip: Some("tool0".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let scene = Scene::new(&without, &[]).unwrap();
    assert!(find(&scene, "base_link#0", "upper_arm_link#0").is_some());
    // The reference pose where base and upper-arm meshes collide: a
    // collision without the SRDF, none of its pairs with it.
    let q = ur5_self_colliding_pose();
    let mut data = Data::new(&without);
    let mut out = Clearances::new(&scene);
    clearance(&without, &mut data, &scene, &q, &mut out).unwrap();
    let s = find(&scene, "base_link#0", "upper_arm_link#0").unwrap();
    assert!(out.pairs[scene.obstacle_pair_count() + s].distance < 0.0);
    assert!(in_collision(&without, &mut data, &scene, &q).unwrap());
    // Off: no self pairs at all; presets from tables have none either.
    let off = Model::from_urdf_file(
        &robot_path("ur5.urdf"),
        &UrdfOptions {
            tip: Some("tool0".into()),
            self_collision: false,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(Scene::new(&off, &[]).unwrap().self_pairs().is_empty());
    assert!(Scene::new(&Model::puma560(), &[])
        .unwrap()
        .self_pairs()
        .is_empty());
}

/// A self pair's gradient: central differences, and zero in the joints
/// before both parts (they move the two together).
#[test]
fn self_collision_gradient_matches_finite_differences() {
    let model = Model::panda();
    let scene = Scene::new(&model, &[]).unwrap();
    let q = [0.2, 0.4, -0.3, -2.0, 0.5, 1.8, 0.3];
    let first = scene.obstacle_pair_count();
    let checked =
        check_clearance_gradient(&model, &scene, &q, first..scene.pair_count(), |k, j, g| {
            let (part, other) = scene.self_pairs()[k - first];
            if j < scene.parts()[other].body.min(scene.parts()[part].body) {
                assert_eq!(g, 0.0);
            }
        });
    assert!(checked > 20, "{checked}");
}

/// The early-stopping minimum skips pairs by bounding spheres; it is still
/// the exact minimum of every pair (obstacles and self-collision).
#[test]
fn min_clearance_is_the_minimum_of_every_pair() {
    use adjconf::collision::min_clearance;
    let model = Model::panda();
    let obstacles = panda_obstacles();
    let scene = Scene::new(&model, &obstacles).unwrap();
    let mut data = Data::new(&model);
    for k in 0..40 {
        let q: Vec<f64> = (0..7)
            .map(|i| 1.5 * (0.37 * i as f64 + 1.3 * k as f64).sin())
            .collect();
        // New buffers: GJK starts as `min_clearance`'s does, so the two
        // agree to the last bit (warm starts: `warm_started_clearance_equals_a_cold_query`).
        let mut out = Clearances::new(&scene);
        clearance(&model, &mut data, &scene, &q, &mut out).unwrap();
        let all = out.min_distance();
        let fast = min_clearance(&model, &mut data, &scene, &q, f64::NEG_INFINITY)
            .unwrap()
            .unwrap();
        assert_eq!(fast.distance, all, "q = {q:?}");
        assert_eq!(
            in_collision(&model, &mut data, &scene, &q).unwrap(),
            all < -1e-9
        );
    }
}

/// The conservative advancement skips far hull pairs by their capsule
/// bounds; along Panda motions among obstacles (self pairs on) its minimum
/// is still a true clearance at the pose it names (the exact minimum of
/// every pair there) and no dense sample (2001 poses, every pair exact)
/// lies more than its tolerance below it.
#[test]
fn motion_clearance_with_hull_screening_is_within_tolerance_of_dense_sampling() {
    use adjconf::collision::{motion_clearance, MotionOptions, MotionProfile};
    let model = Model::panda();
    let obstacles = panda_obstacles()[..2].to_vec();
    let scene = Scene::new(&model, &obstacles).unwrap();
    let mut data = Data::new(&model);
    let mut out = Clearances::new(&scene);
    let options = MotionOptions {
        tolerance: 1e-4,
        relative_tolerance: 0.05,
        ..MotionOptions::default()
    };
    for k in 0..6 {
        let q0: Vec<f64> = (0..7)
            .map(|i| 1.2 * (0.37 * i as f64 + 1.3 * k as f64).sin())
            .collect();
        let q1: Vec<f64> = (0..7)
            .map(|i| 1.2 * (0.53 * i as f64 + 0.7 * k as f64 + 2.0).cos())
            .collect();
        let m = motion_clearance(
            &model,
            &mut data,
            &scene,
            &q0,
            &q1,
            MotionProfile::Cubic,
            &options,
        )
        .unwrap();
        let at = |s: f64| -> Vec<f64> {
            let h = MotionProfile::Cubic.shape(s);
            q0.iter().zip(&q1).map(|(a, b)| a + (b - a) * h).collect()
        };
        clearance(&model, &mut data, &scene, &at(m.s), &mut out).unwrap();
        assert!(
            (out.min_distance() - m.distance).abs() < 1e-12,
            "motion {k}: reported {} at s = {}, exact minimum there {}",
            m.distance,
            m.s,
            out.min_distance()
        );
        let slack = 1e-4_f64.max(0.05 * m.distance);
        let mut dense = f64::INFINITY;
        for j in 0..=2000 {
            clearance(&model, &mut data, &scene, &at(j as f64 / 2000.0), &mut out).unwrap();
            dense = dense.min(out.min_distance());
        }
        assert!(
            dense >= m.distance - slack - 1e-9,
            "motion {k}: dense {dense} below reported {} by more than {slack}",
            m.distance
        );
    }
}

/// `clearance_within`: every pair whose exact clearance is at most `within`
/// is reported exactly (the same numbers as `clearance`); the others are
/// flagged and hold a lower bound above `within`, whose gradient matches
/// central differences of the bound.
#[test]
fn clearance_within_is_exact_near_and_a_lower_bound_far() {
    use adjconf::collision::clearance_within;
    let model = Model::panda();
    let obstacles = panda_obstacles();
    let scene = Scene::new(&model, &obstacles).unwrap();
    let mut data = Data::new(&model);
    let mut shifted = Clearances::new(&scene);
    let within = 0.1;
    let (mut bounds, mut exact_near, mut gradients) = (0, 0, 0);
    for k in 0..40 {
        let q: Vec<f64> = (0..7)
            .map(|i| 1.5 * (0.37 * i as f64 + 1.3 * k as f64).sin())
            .collect();
        // New buffers at each pose: both queries start GJK alike and agree
        // to the last bit (warm starts: `warm_started_clearance_equals_a_cold_query`).
        let (mut all, mut near) = (Clearances::new(&scene), Clearances::new(&scene));
        clearance(&model, &mut data, &scene, &q, &mut all).unwrap();
        clearance_within(&model, &mut data, &scene, &q, within, &mut near).unwrap();
        for p in 0..scene.pair_count() {
            let (e, w) = (&all.pairs[p], &near.pairs[p]);
            if near.exact[p] {
                assert_eq!(e, w);
                assert_eq!(all.gradient.row(p), near.gradient.row(p));
                exact_near += usize::from(e.distance <= within);
                continue;
            }
            bounds += 1;
            assert!(
                e.distance > within,
                "pair {p}: exact {} skipped",
                e.distance
            );
            assert!(w.distance > within && w.distance <= e.distance + 1e-12);
            // The bound's gradient, where the pair stays screened nearby.
            let h = 1e-6;
            for j in 0..7 {
                let mut fd = 0.0;
                let mut screened = true;
                for sign in [1.0, -1.0] {
                    let mut qh = q.clone();
                    qh[j] += sign * h;
                    clearance_within(&model, &mut data, &scene, &qh, within, &mut shifted).unwrap();
                    screened &= !shifted.exact[p];
                    fd += sign * shifted.pairs[p].distance / (2.0 * h);
                }
                if screened {
                    let g = near.gradient[(p, j)];
                    assert!((g - fd).abs() < 1e-5, "pair {p} joint {j}: {g} vs {fd}");
                    gradients += 1;
                }
            }
        }
    }
    assert!(
        bounds > 500 && exact_near > 50 && gradients > 1000,
        "{bounds} {exact_near} {gradients}"
    );
}

/// The queries keep each pair's last GJK simplex as the next start: along
/// a motion (nearby poses), across far jumps (a stale start) and back, the
/// warm-started clearance equals a first query's (fresh buffers) to GJK's
/// tolerance, overlapping pairs (EPA) included, for every pair.
#[test]
fn warm_started_clearance_equals_a_cold_query() {
    use adjconf::collision::clearance_within;
    let model = Model::panda();
    let mut obstacles = panda_obstacles();
    // The floor under the base: box parts and hulls against a box.
    obstacles.push(adjconf::collision::Obstacle::Box {
        center: nalgebra::Vector3::new(0.0, 0.0, -0.05),
        half_extents: nalgebra::Vector3::new(1.0, 1.0, 0.04),
        rpy: [0.0, 0.0, 0.0],
    });
    let scene = Scene::new(&model, &obstacles).unwrap();
    let mut data = Data::new(&model);
    let (mut warm, mut warm_within) = (Clearances::new(&scene), Clearances::new(&scene));
    let (mut overlapping, mut compared) = (0, 0);
    // A slow sweep, then jumps between far poses (±1.5 rad: fingers folded
    // into link 5), then the sweep again.
    let sweep = |k: usize| -> Vec<f64> {
        (0..7)
            .map(|i| 1.4 * (0.37 * i as f64 + 0.02 * k as f64).sin())
            .collect()
    };
    let jump = |k: usize| -> Vec<f64> {
        (0..7)
            .map(|i| 1.5 * (0.37 * i as f64 + 1.3 * k as f64).sin())
            .collect()
    };
    let poses: Vec<Vec<f64>> = (0..60)
        .map(sweep)
        .chain((0..40).map(jump))
        .chain((0..60).map(sweep))
        .collect();
    for q in &poses {
        let mut cold = Clearances::new(&scene);
        clearance(&model, &mut data, &scene, q, &mut cold).unwrap();
        clearance(&model, &mut data, &scene, q, &mut warm).unwrap();
        clearance_within(&model, &mut data, &scene, q, 0.1, &mut warm_within).unwrap();
        for p in 0..scene.pair_count() {
            let (c, w) = (&cold.pairs[p], &warm.pairs[p]);
            assert!(
                (c.distance - w.distance).abs() <= 1e-9,
                "pair {p} at {q:?}: cold {} warm {}",
                c.distance,
                w.distance
            );
            if warm_within.exact[p] {
                let d = warm_within.pairs[p].distance;
                assert!(
                    (c.distance - d).abs() <= 1e-9,
                    "pair {p}: {d} {}",
                    c.distance
                );
            }
            compared += 1;
            overlapping += usize::from(c.distance < 0.0);
        }
        assert_eq!(
            in_collision(&model, &mut data, &scene, q).unwrap(),
            cold.min_distance() < -1e-9
        );
    }
    assert!(
        overlapping > 50 && compared > 10_000,
        "{overlapping} {compared}"
    );
}
