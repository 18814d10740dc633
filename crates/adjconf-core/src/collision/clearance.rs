//! The one clearance query: signed distances of every part × obstacle pair
//! and every self-collision pair at a configuration, with witness points,
//! normals and gradients.

use super::kernel::{segment_box, segment_point};
use super::shape::{
    core_contact, robot_robot_contact, ContactStart, EpaBuffers, ObstacleCore, RobotCore, Warm,
};
use super::{PartShape, Scene};
use crate::algorithm::{forward_kinematics, point_jacobian_column, Data};
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::{DMatrix, Point3, Vector3};

/// A configuration collides when some clearance is below `−COLLISION_TOLERANCE`
/// (SPEC §2: touching is not colliding).
pub const COLLISION_TOLERANCE: f64 = 1e-9;

/// The clearance of one robot part against one obstacle, or against
/// another part of the robot (a self-collision pair).
///
/// `distance` is the signed distance between the two solids (m): positive
/// when apart, negative when they overlap (then its magnitude is the
/// penetration depth, the shortest translation that separates them).
/// `normal` is a unit vector pointing **from the robot towards the
/// obstacle**, and `witness_obstacle − witness_robot = distance · normal`.
/// In a self-collision pair the part on the deeper body plays the robot
/// and the other part the obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairClearance {
    /// Index of the robot part in [`Scene::parts`].
    pub part: usize,
    /// Index of the obstacle in [`Scene::obstacles`]; `M + s` for the
    /// self-collision pair `Scene::self_pairs()[s]` (`M` obstacles).
    pub obstacle: usize,
    /// Signed distance (m).
    pub distance: f64,
    /// Witness point on the robot part's surface (world frame).
    pub witness_robot: Vector3<f64>,
    /// Witness point on the obstacle's surface (world frame).
    pub witness_obstacle: Vector3<f64>,
    /// Unit normal from robot to obstacle (world frame).
    pub normal: Vector3<f64>,
}

impl PairClearance {
    const EMPTY: PairClearance = PairClearance {
        part: 0,
        obstacle: 0,
        distance: f64::INFINITY,
        witness_robot: Vector3::new(0.0, 0.0, 0.0),
        witness_obstacle: Vector3::new(0.0, 0.0, 0.0),
        normal: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// Output buffers of [`clearance`], built once per scene and reused.
#[derive(Debug, Clone)]
pub struct Clearances {
    /// One entry per pair, in pair order (see [`Scene`]).
    pub pairs: Vec<PairClearance>,
    /// `P × n`: row `k` is `∂ distance_k / ∂q = −normalᵀ · J_p(q)` with `p`
    /// the robot witness point and `J_p` its point Jacobian (for a
    /// self-collision pair, only the columns of the joints between the two
    /// bodies: the others move both parts together).
    pub gradient: DMatrix<f64>,
    /// Whether pair `k`'s entry is its exact clearance (always, after
    /// [`clearance`]); `false` after [`clearance_within`] for a far pair,
    /// whose entry is then a proven lower bound (see there).
    pub exact: Vec<bool>,
    /// Per pair, where GJK starts at the next query: the simplex of the
    /// last one (queries along a motion or over solver iterates come at
    /// nearby poses), and EPA's reused buffers.
    starts: Vec<ContactStart>,
    epa: EpaBuffers,
    /// Per pair, the joints that move it ([`Scene::moving_joints`], as
    /// `start..end`), set with the pair at each query for the gradient
    /// pass that follows.
    moving: Vec<[usize; 2]>,
    /// Each part's bounding shapes placed at the query's pose (once per
    /// part, not once per pair), for [`clearance_within`]'s screening.
    placed: Vec<PlacedPart>,
}

/// A part's bounding sphere (world centre, radius) and, for a mesh hull,
/// its bounding capsule (world ends, radius) at one pose.
#[derive(Debug, Clone, Copy)]
struct PlacedPart {
    centre: Vector3<f64>,
    radius: f64,
    capsule: Option<(Point3<f64>, Point3<f64>, f64)>,
    /// Whether the part is a box (its sphere then screens it against
    /// capsules before the iterative box kernel).
    is_box: bool,
}

impl PlacedPart {
    const EMPTY: PlacedPart = PlacedPart {
        centre: Vector3::new(0.0, 0.0, 0.0),
        radius: 0.0,
        capsule: None,
        is_box: false,
    };
}

impl Clearances {
    /// Buffers sized for `scene`.
    pub fn new(scene: &Scene) -> Self {
        let p = scene.pair_count();
        Clearances {
            pairs: vec![PairClearance::EMPTY; p],
            gradient: DMatrix::zeros(p, scene.dof()),
            exact: vec![true; p],
            starts: vec![ContactStart::none(); p],
            epa: EpaBuffers::default(),
            moving: vec![[0, 0]; p],
            placed: vec![PlacedPart::EMPTY; scene.parts().len()],
        }
    }

    /// The pair with the smallest signed distance, if there is a pair.
    pub fn min(&self) -> Option<&PairClearance> {
        self.pairs
            .iter()
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
    }

    /// The smallest signed distance (`+∞` without pairs).
    pub fn min_distance(&self) -> f64 {
        self.min().map_or(f64::INFINITY, |p| p.distance)
    }
}

/// The clearance of pair (`part`, `obstacle`) after forward kinematics
/// (`obstacle ≥ M`: a self-collision pair, see [`Scene::pair`]).
#[inline]
pub(crate) fn pair_clearance(
    scene: &Scene,
    data: &Data,
    part: usize,
    obstacle: usize,
) -> PairClearance {
    pair_clearance_from(
        scene,
        data,
        part,
        obstacle,
        &mut ContactStart::none(),
        &mut EpaBuffers::default(),
    )
}

/// [`pair_clearance`] with GJK started from `start` (updated to the new
/// query's final simplex, see [`PairStarts`]) and EPA in `epa`'s buffers:
/// the same distance (to GJK's tolerance), fewer iterations at a pose
/// near the previous one.
#[inline]
pub(crate) fn pair_clearance_from(
    scene: &Scene,
    data: &Data,
    part: usize,
    obstacle: usize,
    start: &mut ContactStart,
    epa: &mut EpaBuffers,
) -> PairClearance {
    let m = scene.obstacles().len();
    let warm = Warm { start, epa };
    if obstacle >= m {
        return self_clearance(scene, data, obstacle - m, warm);
    }
    scene.fixed_clearance(part, obstacle).unwrap_or_else(|| {
        core_clearance(scene, &scene.robot_core(data, part), part, obstacle, warm)
    })
}

/// GJK starts for a list of pairs that a caller queries again and again
/// (the step NLP's clearance rows over the solver's iterates), with the
/// EPA buffers: see [`pair_clearance_from`].
#[derive(Debug, Clone, Default)]
pub(crate) struct PairStarts {
    starts: Vec<ContactStart>,
    epa: EpaBuffers,
}

impl PairStarts {
    /// Starts for `count` pairs, none known yet.
    pub(crate) fn new(count: usize) -> Self {
        PairStarts {
            starts: vec![ContactStart::none(); count],
            epa: EpaBuffers::default(),
        }
    }

    /// The clearance of pair (`part`, `obstacle`), the `index`-th of the
    /// caller's list, from its last GJK simplex (see [`PairStarts::warm`]).
    #[inline]
    pub(crate) fn pair_clearance(
        &mut self,
        scene: &Scene,
        data: &Data,
        index: usize,
        part: usize,
        obstacle: usize,
    ) -> PairClearance {
        let Warm { start, epa } = self.warm(index);
        pair_clearance_from(scene, data, part, obstacle, start, epa)
    }

    /// The start of the `index`-th pair of the list and the EPA buffers.
    /// Panics when `index` is beyond the list (a caller's bug: starts of
    /// one pair must never serve another, whose shapes differ).
    #[inline]
    pub(crate) fn warm(&mut self, index: usize) -> Warm<'_> {
        Warm {
            start: &mut self.starts[index],
            epa: &mut self.epa,
        }
    }
}

/// Entry `j` of the gradient of a pair's distance (`∂ distance / ∂q_j`)
/// after forward kinematics: `−n·J_p` in the joints that move the pair
/// ([`Scene::moving_joints`]), 0 elsewhere.
#[inline]
pub(crate) fn pair_gradient_entry(scene: &Scene, data: &Data, c: &PairClearance, j: usize) -> f64 {
    if scene.moving_joints(c.part, c.obstacle).contains(&j) {
        -c.normal
            .dot(&point_jacobian_column(data, j, &c.witness_robot))
    } else {
        0.0
    }
}

/// The clearance of self-collision pair `s` after forward kinematics.
pub(crate) fn self_clearance(
    scene: &Scene,
    data: &Data,
    s: usize,
    warm: Warm<'_>,
) -> PairClearance {
    let (part, other) = scene.self_pairs()[s];
    let (r_robot, r_other) = (scene.parts()[part].radius, scene.parts()[other].radius);
    let c = robot_robot_contact(
        &scene.robot_core(data, part),
        &scene.robot_core(data, other),
        warm,
    );
    PairClearance {
        part,
        obstacle: scene.obstacles().len() + s,
        distance: c.dist - r_robot - r_other,
        witness_robot: c.robot.coords + c.normal * r_robot,
        witness_obstacle: c.obstacle.coords - c.normal * r_other,
        normal: c.normal,
    }
}

/// The clearance of pair (`part`, `obstacle`) from the part's world core
/// (placed once per part, not once per pair); a part fixed to the base
/// answers from the scene's once-computed clearances.
#[inline]
pub(crate) fn part_clearance(
    scene: &Scene,
    robot: &RobotCore,
    part: usize,
    obstacle: usize,
    warm: Warm<'_>,
) -> PairClearance {
    scene
        .fixed_clearance(part, obstacle)
        .unwrap_or_else(|| core_clearance(scene, robot, part, obstacle, warm))
}

/// [`part_clearance`] by the kernel, always.
#[inline]
pub(crate) fn core_clearance(
    scene: &Scene,
    robot: &RobotCore,
    part: usize,
    obstacle: usize,
    warm: Warm<'_>,
) -> PairClearance {
    let (core, r_obstacle) = scene.core(obstacle);
    let r_robot = scene.parts()[part].radius;
    let c = core_contact(robot, core, warm);
    PairClearance {
        part,
        obstacle,
        distance: c.dist - r_robot - r_obstacle,
        witness_robot: c.robot.coords + c.normal * r_robot,
        witness_obstacle: c.obstacle.coords - c.normal * *r_obstacle,
        normal: c.normal,
    }
}

fn check(model: &Model, data: &Data, scene: &Scene, q: &[f64]) -> Result<()> {
    scene.check_model(model)?;
    crate::error::check_len("data (built for another model)", model.dof(), data.dof())?;
    model.check_configuration("q", q)
}

/// THE clearance query: for configuration `q`, the signed distance of every
/// part × obstacle pair and every self-collision pair with witness points
/// and normal (`out.pairs`), and
/// its gradient with respect to `q` (`out.gradient`). Runs forward
/// kinematics into `data`; allocates nothing.
///
/// The gradient is `−nᵀ·J_p(q)`: moving the robot witness point `p` by `δp`
/// changes the distance by `−n·δp` (the normal points towards the obstacle).
/// It is the derivative wherever the closest points are unique.
pub fn clearance(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q: &[f64],
    out: &mut Clearances,
) -> Result<()> {
    clearance_screened(model, data, scene, q, f64::INFINITY, out)
}

/// The clearance query exact within a distance: as [`clearance`] for
/// every pair whose clearance may be at most `within` (m), while a pair with
/// a mesh hull or a box part whose bounding shapes ([`Scene`]'s closed-form
/// bound) are already farther apart than `within` gets their signed
/// distance instead (or the bounding spheres' when those are already
/// that far apart) — a proven lower bound of its clearance, above
/// `within` — with their witness points, normal and the bound's exact
/// gradient, and `out.exact[k] =
/// false`. So every pair with clearance `≤ within` is exact, and no far
/// pair is reported nearer than `within`. A bounding capsule holds every
/// vertex of its hull (a part's signed distance only falls when it
/// grows); a box part is bounded the same way, by itself against a point
/// or a segment core (closed form) and by its bounding sphere otherwise;
/// pairs of capsule parts against obstacles are always exact (their kernels
/// cost no more than a bound). Parts fixed to the base answer their obstacle
/// pairs from the scene (computed once, exact). The planner's
/// rows need pairs within the step's activation distance (SPEC margin +
/// reach), so that is the `within` to give. Allocates nothing.
pub fn clearance_within(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q: &[f64],
    within: f64,
    out: &mut Clearances,
) -> Result<()> {
    if within.is_nan() {
        return Err(Error::invalid("within", "must not be NaN"));
    }
    clearance_screened(model, data, scene, q, within, out)
}

/// [`clearance`] with hull pairs whose capsule bound exceeds `within`
/// reported by the bound (`within = ∞`: every pair exact).
fn clearance_screened(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q: &[f64],
    within: f64,
    out: &mut Clearances,
) -> Result<()> {
    check(model, data, scene, q)?;
    crate::error::check_len(
        "clearances.exact (built for another scene)",
        scene.pair_count(),
        out.exact.len(),
    )?;
    crate::error::check_len(
        "clearances (built for another scene)",
        scene.pair_count(),
        out.pairs.len(),
    )?;
    crate::error::check_len(
        "clearances (built for another scene)",
        scene.pair_count(),
        out.starts.len(),
    )?;
    crate::error::check_len(
        "clearances (built for another scene)",
        scene.parts().len(),
        out.placed.len(),
    )?;
    crate::error::check_len(
        "clearances (built for another scene)",
        scene.pair_count(),
        out.moving.len(),
    )?;
    let (m, pairs, dof) = (scene.obstacles().len(), scene.pair_count(), model.dof());
    if out.gradient.shape() != (pairs, dof) {
        return Err(Error::invalid(
            "clearances.gradient",
            format!(
                "must be {pairs}×{dof}, got {}×{}",
                out.gradient.nrows(),
                out.gradient.ncols()
            ),
        ));
    }
    forward_kinematics(model, data, q)?;
    scene.check_poses(data)?;
    if within < f64::INFINITY {
        place_bounds(scene, data, &mut out.placed);
    }
    for part in 0..scene.parts().len() {
        // The part's world core, placed at its first exact pair (most
        // parts' pairs are all screened or fixed at a given pose).
        let mut robot = None;
        // Joints at or after the part's body do not move it.
        let moving = scene.parts()[part].body.min(dof);
        for obstacle in 0..m {
            let k = part * m + obstacle;
            let (c, exact) = match scene.fixed_clearance(part, obstacle) {
                Some(c) => (c, true),
                None => match screened(scene, data, &out.placed, part, obstacle, within) {
                    Some(bound) => (bound, false),
                    None => {
                        let warm = Warm {
                            start: &mut out.starts[k],
                            epa: &mut out.epa,
                        };
                        let robot = robot.get_or_insert_with(|| scene.robot_core(data, part));
                        (core_clearance(scene, robot, part, obstacle, warm), true)
                    }
                },
            };
            out.exact[k] = exact;
            out.moving[k] = [0, moving];
            out.pairs[k] = c;
        }
    }
    let first = scene.obstacle_pair_count();
    for s in 0..scene.self_pairs().len() {
        let k = first + s;
        let part = scene.self_pairs()[s].0;
        let (c, exact) = match screened(scene, data, &out.placed, part, m + s, within) {
            Some(bound) => (bound, false),
            None => {
                let warm = Warm {
                    start: &mut out.starts[k],
                    epa: &mut out.epa,
                };
                (self_clearance(scene, data, s, warm), true)
            }
        };
        out.exact[k] = exact;
        let moving = scene.moving_joints(c.part, c.obstacle);
        out.moving[k] = [moving.start, moving.end];
        out.pairs[k] = c;
    }
    // The gradients, `−n·J_p` per pair, a joint at a time: the gradient is
    // column-major (P × n, entry (k, j) at j·P + k), so each joint's column
    // is written in order, with that joint's motion subspace loaded once.
    // A scene without pairs (every part ignored) has no gradient to write,
    // and `chunks_exact_mut` takes no zero length.
    if pairs == 0 {
        return Ok(());
    }
    for (j, column) in out
        .gradient
        .as_mut_slice()
        .chunks_exact_mut(pairs)
        .enumerate()
    {
        for ((g, c), &[start, end]) in column.iter_mut().zip(&out.pairs).zip(&out.moving) {
            *g = if start <= j && j < end {
                -c.normal
                    .dot(&point_jacobian_column(data, j, &c.witness_robot))
            } else {
                0.0
            };
        }
    }
    Ok(())
}

/// Every part's bounding shapes at the pose in `data` (see [`PlacedPart`]).
fn place_bounds(scene: &Scene, data: &Data, placed: &mut [PlacedPart]) {
    for (part, slot) in placed.iter_mut().enumerate() {
        let p = &scene.parts()[part];
        let pose = &data.body_poses[p.body];
        let (centre, radius) = scene.part_sphere(part);
        *slot = PlacedPart {
            centre: pose.transform_point(&centre),
            radius,
            capsule: scene.hull_capsule(part).map(|(a, b, r)| {
                (
                    pose.transform_point(&a).into(),
                    pose.transform_point(&b).into(),
                    r,
                )
            }),
            is_box: matches!(p.shape, PartShape::Box { .. }),
        };
    }
}

/// A closed-form bound of a hull or box pair when it exceeds `within` (the
/// pair then needs no exact distance), `None` otherwise: the bounding
/// spheres' when they already suffice (a few flops), then a part's sphere
/// where the next bound is an iterative kernel ([`sphere_first_bound`]: a
/// box part against a capsule, a hull against a box obstacle), else the
/// tighter bounding shapes' ([`Scene::capsule_bound`]). Each is a lower bound of the pair's distance (a
/// solid's signed distance only falls when it grows), so a pair whose
/// clearance is within `within` is never settled by one.
#[inline]
fn screened(
    scene: &Scene,
    data: &Data,
    placed: &[PlacedPart],
    part: usize,
    obstacle: usize,
    within: f64,
) -> Option<PairClearance> {
    if within == f64::INFINITY || !scene.pair_has_polytope(part, obstacle) {
        return None;
    }
    let m = scene.obstacles().len();
    let me = &placed[part];
    let other = (obstacle >= m).then(|| &placed[scene.self_pairs()[obstacle - m].1]);
    let (c2, r2) = match other {
        Some(o) => (o.centre, o.radius),
        None => scene.obstacle_sphere(obstacle),
    };
    // The bounding spheres' signed distance (the exact gradient of the
    // bound: the robot witness lies on the line of the centres).
    if r2.is_finite() {
        let gap = c2 - me.centre;
        let length = gap.norm();
        let distance = length - me.radius - r2;
        if length > 0.0 && distance > within {
            let normal = gap / length;
            return Some(PairClearance {
                part,
                obstacle,
                distance,
                witness_robot: me.centre + normal * me.radius,
                witness_obstacle: c2 - normal * r2,
                normal,
            });
        }
    }
    sphere_first_bound(scene, me, other, part, obstacle)
        .filter(|b| b.distance > within)
        .or_else(|| {
            scene
                .capsule_bound(data, part, obstacle)
                .filter(|b| b.distance > within)
        })
}

/// A bound by a part's bounding sphere where the next one is an iterative
/// kernel: for a box part against a capsule (a capsule obstacle, or a hull
/// part's bounding capsule in a self pair, either side), the box's sphere
/// against the capsule; for a hull part against a box obstacle (a floor
/// slab, whose own bounding sphere is too large to settle anything), the
/// hull's sphere against the box. The signed distance with witnesses,
/// normal (robot to obstacle) and so the bound's exact gradient: the robot
/// witness lies on the line from the sphere's centre (or the capsule's
/// closest point) along the normal. `None` for the other pairs.
#[inline]
fn sphere_first_bound(
    scene: &Scene,
    me: &PlacedPart,
    other: Option<&PlacedPart>,
    part: usize,
    obstacle: usize,
) -> Option<PairClearance> {
    // The capsule on the obstacle's side and the robot's sphere, or the
    // reverse.
    let (a, b, r_capsule, sphere, robot_is_sphere) = match other {
        None if me.is_box => match scene.core(obstacle) {
            (ObstacleCore::Segment(o), r) => (o.a, o.b, *r, me, true),
            _ => return None,
        },
        None => match scene.core(obstacle) {
            // A hull's sphere against a box obstacle (a floor slab, whose
            // own bounding sphere is huge): the point–box kernel, closed
            // form, before the iterative capsule–box one.
            (ObstacleCore::Cuboid(g, ..), r) if me.capsule.is_some() => {
                let centre = Point3::from(me.centre);
                let c = segment_box(&centre, &centre, g);
                return Some(PairClearance {
                    part,
                    obstacle,
                    distance: c.dist - me.radius - r,
                    witness_robot: c.robot.coords + c.normal * me.radius,
                    witness_obstacle: c.obstacle.coords - c.normal * *r,
                    normal: c.normal,
                });
            }
            _ => return None,
        },
        Some(o) if me.is_box => {
            let (a, b, r) = o.capsule?;
            (a, b, r, me, true)
        }
        Some(o) if o.is_box => {
            let (a, b, r) = me.capsule?;
            (a, b, r, o, false)
        }
        Some(_) => return None,
    };
    let c = segment_point(&a, &b, &Point3::from(sphere.centre));
    let distance = c.dist - r_capsule - sphere.radius;
    Some(if robot_is_sphere {
        // The kernel's robot side is the capsule: turn it around.
        PairClearance {
            part,
            obstacle,
            distance,
            witness_robot: sphere.centre - c.normal * sphere.radius,
            witness_obstacle: c.robot.coords + c.normal * r_capsule,
            normal: -c.normal,
        }
    } else {
        PairClearance {
            part,
            obstacle,
            distance,
            witness_robot: c.robot.coords + c.normal * r_capsule,
            witness_obstacle: c.obstacle.coords - c.normal * sphere.radius,
            normal: c.normal,
        }
    })
}

/// The smallest clearance at `q`, without gradients, stopping at the first
/// pair whose distance is below `stop_below` (fast feasibility: pass
/// `−∞` for the true minimum). Returns that pair, or the minimum pair when
/// none is below; `None` when the scene has no pairs.
pub fn min_clearance(
    model: &Model,
    data: &mut Data,
    scene: &Scene,
    q: &[f64],
    stop_below: f64,
) -> Result<Option<PairClearance>> {
    check(model, data, scene, q)?;
    forward_kinematics(model, data, q)?;
    scene.check_poses(data)?;
    Ok(min_clearance_after_fk(scene, data, stop_below, None))
}

/// The minimum by branch and bound: a pair whose lower bound (bounding
/// spheres; capsules too for a mesh hull, [`Scene::pair_lower_bound`]) is
/// already above the best distance so far cannot be the
/// minimum, nor below `stop_below` (the best is not, or the search would
/// have stopped), so it is skipped; the answer is the exact minimum.
fn min_clearance_after_fk(
    scene: &Scene,
    data: &Data,
    stop_below: f64,
    starts: Option<&mut PairStarts>,
) -> Option<PairClearance> {
    let mut starts = starts;
    let mut best: Option<PairClearance> = None;
    // Without kept starts: a new start per pair, one EPA's buffers for the
    // query's overlapping pairs.
    let (mut fresh, mut epa) = (ContactStart::none(), EpaBuffers::default());
    let (m, first) = (scene.obstacles().len(), scene.obstacle_pair_count());
    // The capsule bound only when the spheres' does not settle it.
    let beaten = |best: &Option<PairClearance>, part: usize, obstacle: usize| {
        best.is_some_and(|b| scene.pair_bound_reaches(data, part, obstacle, b.distance))
    };
    for part in 0..scene.parts().len() {
        let robot = scene.robot_core(data, part);
        for obstacle in 0..scene.obstacles().len() {
            if beaten(&best, part, obstacle) {
                continue;
            }
            let c = part_clearance(
                scene,
                &robot,
                part,
                obstacle,
                warm_of(&mut starts, &mut fresh, &mut epa, part * m + obstacle),
            );
            if best.is_none_or(|b| c.distance < b.distance) {
                best = Some(c);
            }
            if c.distance < stop_below {
                return best;
            }
        }
    }
    for s in 0..scene.self_pairs().len() {
        let part = scene.self_pairs()[s].0;
        if beaten(&best, part, m + s) {
            continue;
        }
        let c = self_clearance(
            scene,
            data,
            s,
            warm_of(&mut starts, &mut fresh, &mut epa, first + s),
        );
        if best.is_none_or(|b| c.distance < b.distance) {
            best = Some(c);
        }
        if c.distance < stop_below {
            return best;
        }
    }
    best
}

/// Pair `k`'s kept start when there are kept starts, else `fresh` (reset).
#[inline]
fn warm_of<'w>(
    starts: &'w mut Option<&mut PairStarts>,
    fresh: &'w mut ContactStart,
    epa: &'w mut EpaBuffers,
    k: usize,
) -> Warm<'w> {
    match starts {
        Some(kept) => kept.warm(k),
        None => {
            *fresh = ContactStart::none();
            Warm { start: fresh, epa }
        }
    }
}

/// Whether `q` collides: some clearance below `−COLLISION_TOLERANCE`
/// (touching is not colliding).
pub fn in_collision(model: &Model, data: &mut Data, scene: &Scene, q: &[f64]) -> Result<bool> {
    Ok(min_clearance(model, data, scene, q, -COLLISION_TOLERANCE)?
        .is_some_and(|c| c.distance < -COLLISION_TOLERANCE))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gradient as the query wrote it before the joint-by-joint pass,
    /// kept verbatim: per pair, `−n·J_p` in its moving joints, 0 elsewhere.
    fn per_pair_gradient(scene: &Scene, data: &Data, out: &Clearances) -> DMatrix<f64> {
        let (pairs, dof) = (scene.pair_count(), scene.dof());
        let mut g = DMatrix::zeros(pairs, dof);
        let gradient = g.as_mut_slice();
        for k in 0..pairs {
            let c = &out.pairs[k];
            let moving = scene.moving_joints(c.part, c.obstacle);
            for j in 0..dof {
                gradient[j * pairs + k] = if moving.contains(&j) {
                    -c.normal
                        .dot(&point_jacobian_column(data, j, &c.witness_robot))
                } else {
                    0.0
                };
            }
        }
        g
    }

    /// The joint-by-joint gradient pass equals the per-pair loops bit for
    /// bit (the same expression per entry), for `clearance` and
    /// `clearance_within` (exact and bounded pairs), on the Panda among
    /// obstacles with self-collision and on the PUMA's capsules.
    #[test]
    fn gradient_pass_equals_the_per_pair_loops_bit_for_bit() {
        let obstacles = crate::test_support::arm_obstacles();
        let mut rand = crate::test_support::uniform(0x2545_f491_4f6c_dd1d);
        let mut compared = 0;
        for model in [Model::panda(), Model::puma560()] {
            let scene = Scene::new(&model, &obstacles).unwrap();
            let mut data = Data::new(&model);
            let mut out = Clearances::new(&scene);
            for k in 0..60 {
                let q: Vec<f64> = (0..model.dof()).map(|_| 3.0 * rand() - 1.5).collect();
                let within = [f64::INFINITY, 0.1, 0.25][k % 3];
                clearance_within(&model, &mut data, &scene, &q, within, &mut out).unwrap();
                let want = per_pair_gradient(&scene, &data, &out);
                for (g, w) in out.gradient.iter().zip(want.iter()) {
                    assert_eq!(g.to_bits(), w.to_bits(), "pose {k}");
                }
                compared += 1;
            }
        }
        assert_eq!(compared, 120);
    }

    /// A scene without pairs (no obstacles, no self pairs: what a robot
    /// whose every mesh was ignored leaves) answers every query with no
    /// pairs and an empty gradient, not a panic.
    #[test]
    fn a_scene_without_pairs_answers_empty() {
        let model = Model::puma560();
        let scene = Scene::new(&model, &[]).unwrap();
        assert_eq!(scene.pair_count(), 0);
        let mut data = Data::new(&model);
        let mut out = Clearances::new(&scene);
        let q = vec![0.1; model.dof()];
        clearance(&model, &mut data, &scene, &q, &mut out).unwrap();
        clearance_within(&model, &mut data, &scene, &q, 0.1, &mut out).unwrap();
        assert_eq!(out.gradient.shape(), (0, model.dof()));
        assert!(out.pairs.is_empty());
    }
}
