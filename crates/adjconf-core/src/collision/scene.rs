//! A collision scene: a model's collision parts and the obstacles, with every
//! obstacle's core (and its frame) built once so that queries allocate
//! nothing.

use super::hull::Hull;
use super::kernel::{
    segment_box, segment_parallelogram, segment_point, segment_segment, OrientedBox, Parallelogram,
};
use super::shape::{ObstacleCore, Prism, RobotCore};
use super::{Obstacle, PairClearance};
use crate::algorithm::{joint_origins_at_zero, Data};
use crate::error::{check_finite, Error, Result};
use crate::model::{bounding_capsule, part_link, JointKind, LinkCapsule, Model, Pose};
use nalgebra::{Point3, Vector3};
use parry3d_f64::shape::{Cuboid, Segment};

/// The geometry of one robot part, in its body frame.
#[derive(Debug, Clone, PartialEq)]
pub enum PartShape {
    /// A capsule: the segment `from`–`to` grown by the part's radius
    /// (radius 0: a bare segment, the planar arm's links).
    Capsule {
        /// First end point (body frame).
        from: Vector3<f64>,
        /// Second end point (body frame).
        to: Vector3<f64>,
    },
    /// A box (from a URDF `<collision><box>`).
    Box {
        /// Placement of the box in the body frame.
        placement: Pose,
        /// Half-extents (m).
        half_extents: Vector3<f64>,
    },
    /// The convex hull of a URDF collision mesh.
    Hull {
        /// The hull's vertices in the body frame.
        vertices: Vec<Vector3<f64>>,
    },
}

/// A collision part of the robot: a link capsule, box or mesh hull.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotPart {
    /// Name, for reports.
    pub name: String,
    /// The body it is fixed to.
    pub body: usize,
    /// Its core geometry.
    pub shape: PartShape,
    /// Radius grown around the core (m); 0 for boxes and hulls.
    pub radius: f64,
    /// Core vertices (segment ends, box corners, hull vertices) in the body frame: every
    /// core point is a convex combination of them (motion bounds).
    pub(crate) vertices: Vec<Vector3<f64>>,
    /// For each joint `j`, a bound of the distance from joint `j`'s axis of
    /// any core point, as the length of the chain of joint origins
    /// (constant for revolute joints; prismatic joints in the chain add
    /// their travel, see [`super::motion_clearance`]). Zero for joints that
    /// do not move the part.
    pub(crate) reach: Vec<f64>,
}

/// Everything a clearance query needs, built once from a [`Model`] and the
/// obstacles. Obstacle pairs are numbered part-major: pair
/// `k = part · M + obstacle` with `M` obstacles; after them come the
/// self-collision pairs, `k = P · M + s` for the `s`-th of
/// [`Scene::self_pairs`] (its [`PairClearance::obstacle`](super::PairClearance)
/// is then `M + s`). Parts are the model's capsules in model order (a
/// preset's first), the extra segments, its boxes, then its mesh hulls.
///
/// Self-collision pairs (when the model asks for them,
/// [`Model::self_collision`]) are every two parts on bodies that are
/// neither the same nor adjacent in the chain, minus the link pairs the
/// model disables (an SRDF's `<disable_collisions>`).
#[derive(Debug, Clone)]
pub struct Scene {
    parts: Vec<RobotPart>,
    /// The convex hull of each part that is a mesh (`None` otherwise).
    hulls: Vec<Option<Hull>>,
    obstacles: Vec<Obstacle>,
    cores: Vec<(ObstacleCore, f64)>,
    /// `(part, other)`: `part` on the deeper body.
    self_pairs: Vec<(usize, usize)>,
    /// A sphere holding each part (centre in the body frame, radius with
    /// the part's own), for lower bounds of its distances.
    part_spheres: Vec<(Vector3<f64>, f64)>,
    /// A sphere holding each obstacle (world frame); radius ∞ for a prism.
    obstacle_spheres: Vec<(Vector3<f64>, f64)>,
    /// A capsule holding each mesh hull part (segment ends in the body
    /// frame, radius), `None` for the other parts: the closed-form lower
    /// bound of a hull pair's distance ([`Scene::pair_lower_bound`]).
    hull_capsules: Vec<Option<BodyCapsule>>,
    /// The clearance of each part × obstacle pair whose part is fixed to
    /// the base (body 0, placed by no joint), computed once: it is the same
    /// at every configuration. `None` for the pairs of moving parts.
    fixed_clearances: Vec<Option<PairClearance>>,
    dof: usize,
}

/// A part's shape for the closed-form bounds: a capsule (a hull's bounding
/// capsule, a capsule part itself), or a box part's box.
enum BoundShape {
    Capsule(Point3<f64>, Point3<f64>, f64),
    Box(OrientedBox),
}

/// A part's bounding capsule placed in the world ([`Scene::placed_bound`]).
pub(crate) struct PlacedBound {
    ends: [Vector3<f64>; 2],
    radius: f64,
}

impl PlacedBound {
    /// After forward kinematics: a bound of the distance of every point of
    /// the part from joint `j`'s axis at this pose (revolute), or 1
    /// (prismatic: every point moves with the joint's unit speed) — in both
    /// cases a bound of the speed of the part's points per unit of `q_j`.
    /// It is the speed `|s_j.linear + s_j.angular × x|` (`s_j` the joint's
    /// world motion subspace) at the capsule's ends plus its radius times
    /// `|s_j.angular|`: the speed is affine in `x`, so its norm is convex and
    /// largest at an end of the segment. Only for joints before the part's
    /// body.
    #[inline]
    pub(crate) fn axis_distance(&self, data: &Data, j: usize) -> f64 {
        let s = &data.motion_subspaces[j];
        let speed = |w: &Vector3<f64>| (s.linear + s.angular.cross(w)).norm();
        speed(&self.ends[0]).max(speed(&self.ends[1])) + self.radius * s.angular.norm()
    }
}

/// A capsule fixed to a body: segment ends (body frame) and radius.
type BodyCapsule = (Vector3<f64>, Vector3<f64>, f64);

/// The centroid of `points` and the largest distance from it.
fn bounding_sphere(points: &[Vector3<f64>]) -> (Vector3<f64>, f64) {
    let centre = points.iter().sum::<Vector3<f64>>() / points.len().max(1) as f64;
    let radius = points
        .iter()
        .map(|p| (p - centre).norm())
        .fold(0.0, f64::max);
    (centre, radius)
}

/// Largest world coordinate (m) a robot part may reach in a query.
const MAX_WORLD_COORDINATE: f64 = 1e9;

fn box_corners(placement: &Pose, h: &Vector3<f64>) -> Vec<Vector3<f64>> {
    let mut corners = Vec::with_capacity(8);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                corners.push(placement.transform_point(&Vector3::new(
                    sx * h.x,
                    sy * h.y,
                    sz * h.z,
                )));
            }
        }
    }
    corners
}

impl Scene {
    /// The scene of `model`'s capsules and boxes against `obstacles`.
    /// Obstacles are checked ([`Obstacle::validate`], errors name
    /// `obstacle[i].field`).
    pub fn new(model: &Model, obstacles: &[Obstacle]) -> Result<Scene> {
        Self::with_link_segments(model, &[], obstacles)
    }

    /// As [`Scene::new`], with extra parts `segments` after the model's
    /// capsules; their radius may be 0 (bare segments: the planar arm's
    /// links when no link radius is given).
    pub fn with_link_segments(
        model: &Model,
        segments: &[LinkCapsule],
        obstacles: &[Obstacle],
    ) -> Result<Scene> {
        model.validate()?;
        let mut parts = Vec::new();
        for c in &model.capsules {
            parts.push((
                c.name.clone(),
                c.body,
                PartShape::Capsule {
                    from: c.from,
                    to: c.to,
                },
                c.radius,
            ));
        }
        for (i, c) in segments.iter().enumerate() {
            let what = format!("segment[{i}] ('{}')", c.name);
            model.check_body(&format!("{what}.link"), c.body)?;
            check_finite(&format!("{what}.from"), c.from.as_slice())?;
            check_finite(&format!("{what}.to"), c.to.as_slice())?;
            if !(c.radius.is_finite() && c.radius >= 0.0) {
                return Err(Error::invalid(
                    format!("{what}.radius"),
                    format!("must be finite and >= 0, got {}", c.radius),
                ));
            }
            parts.push((
                c.name.clone(),
                c.body,
                PartShape::Capsule {
                    from: c.from,
                    to: c.to,
                },
                c.radius,
            ));
        }
        for b in &model.boxes {
            parts.push((
                b.name.clone(),
                b.body,
                PartShape::Box {
                    placement: b.placement,
                    half_extents: b.half_extents,
                },
                0.0,
            ));
        }
        let mut hulls: Vec<Option<Hull>> = vec![None; parts.len()];
        for m in &model.meshes {
            let points: Vec<Point3<f64>> = m.vertices.iter().map(|v| Point3::from(*v)).collect();
            let hull = Hull::new(&points).ok_or_else(|| {
                Error::invalid(
                    format!("mesh '{}' ({})", m.name, m.source),
                    "has no convex hull (its vertices are degenerate)",
                )
            })?;
            let vertices = hull.points().iter().map(|p| p.coords).collect();
            parts.push((m.name.clone(), m.body, PartShape::Hull { vertices }, 0.0));
            hulls.push(Some(hull));
        }
        let parts = Self::with_reach(model, parts)?;
        let self_pairs = Self::self_pairs_of(model, &parts);
        let mut cores = Vec::with_capacity(obstacles.len());
        for (i, o) in obstacles.iter().enumerate() {
            o.validate(&format!("obstacle[{i}]"))?;
            cores.push(match o {
                Obstacle::Sphere { center, radius } => {
                    (ObstacleCore::Point(Point3::from(*center)), *radius)
                }
                Obstacle::Cylinder { from, to, radius }
                | Obstacle::Capsule { from, to, radius } => (
                    ObstacleCore::Segment(Segment::new((*from).into(), (*to).into())),
                    *radius,
                ),
                Obstacle::Plate {
                    vertices,
                    half_thickness,
                } => (
                    ObstacleCore::Parallelogram(Parallelogram::new(vertices)),
                    *half_thickness,
                ),
                Obstacle::Box {
                    center,
                    half_extents,
                    rpy,
                } => {
                    let rotation = Obstacle::box_rotation(*rpy);
                    (
                        ObstacleCore::Cuboid(
                            OrientedBox::new(*center, rotation, *half_extents),
                            Cuboid::new(*half_extents),
                            Pose {
                                rotation,
                                translation: *center,
                            }
                            .to_isometry(),
                        ),
                        0.0,
                    )
                }
                Obstacle::Polygon(p) => (ObstacleCore::Prism(Prism::new(p.vertices())), 0.0),
            });
        }
        let part_spheres = parts
            .iter()
            .map(|p| {
                let (c, r) = bounding_sphere(&p.vertices);
                (c, r + p.radius)
            })
            .collect();
        let obstacle_spheres = obstacles
            .iter()
            .map(|o| match o {
                Obstacle::Sphere { center, radius } => (*center, *radius),
                Obstacle::Cylinder { from, to, radius }
                | Obstacle::Capsule { from, to, radius } => {
                    let (c, r) = bounding_sphere(&[*from, *to]);
                    (c, r + radius)
                }
                Obstacle::Plate {
                    vertices,
                    half_thickness,
                } => {
                    let corners = [
                        vertices[0],
                        vertices[1],
                        vertices[2],
                        vertices[1] + vertices[2] - vertices[0],
                    ];
                    let (c, r) = bounding_sphere(&corners);
                    (c, r + half_thickness)
                }
                Obstacle::Box {
                    center,
                    half_extents,
                    ..
                } => (*center, half_extents.norm()),
                Obstacle::Polygon(_) => (Vector3::zeros(), f64::INFINITY),
            })
            .collect();
        let hull_capsules = parts
            .iter()
            .map(|p| match p.shape {
                PartShape::Hull { .. } => {
                    let c = bounding_capsule(&p.name, p.body, &p.vertices);
                    Some((c.from, c.to, c.radius))
                }
                _ => None,
            })
            .collect();
        let mut scene = Scene {
            parts,
            hulls,
            obstacles: obstacles.to_vec(),
            cores,
            self_pairs,
            part_spheres,
            obstacle_spheres,
            hull_capsules,
            fixed_clearances: Vec::new(),
            dof: model.dof(),
        };
        scene.fixed_clearances = scene.clearances_of_fixed_parts(model)?;
        Ok(scene)
    }

    /// The clearance of every pair of a part on the base (body 0) against
    /// an obstacle, at `q = 0` (the base's pose depends on no joint, so
    /// these hold at every configuration); `None` for the other pairs.
    fn clearances_of_fixed_parts(&self, model: &Model) -> Result<Vec<Option<PairClearance>>> {
        let mut data = Data::new(model);
        crate::algorithm::forward_kinematics(model, &mut data, &vec![0.0; model.dof()])?;
        let m = self.obstacles.len();
        Ok((0..self.obstacle_pair_count())
            .map(|k| {
                let (part, obstacle) = (k / m, k % m);
                (self.parts[part].body == 0).then(|| {
                    super::clearance::core_clearance(
                        self,
                        &self.robot_core(&data, part),
                        part,
                        obstacle,
                        super::shape::Warm {
                            start: &mut super::shape::ContactStart::none(),
                            epa: &mut Default::default(),
                        },
                    )
                })
            })
            .collect())
    }

    /// The clearance of pair (`part`, `obstacle < M`) when the part is fixed
    /// to the base (computed once), `None` otherwise.
    #[inline]
    pub(crate) fn fixed_clearance(&self, part: usize, obstacle: usize) -> Option<PairClearance> {
        self.fixed_clearances
            .get(part * self.obstacles.len() + obstacle)
            .copied()
            .flatten()
    }

    /// The self-collision pairs `(part, other)` of the model's parts, the
    /// first on the deeper body: parts on bodies neither equal nor adjacent,
    /// whose links the model does not disable.
    fn self_pairs_of(model: &Model, parts: &[RobotPart]) -> Vec<(usize, usize)> {
        let Some(sc) = &model.self_collision else {
            return Vec::new();
        };
        let mut pairs = Vec::new();
        for i in 0..parts.len() {
            for j in i + 1..parts.len() {
                let (a, b) = (&parts[i], &parts[j]);
                if a.body.abs_diff(b.body) <= 1
                    || sc.is_disabled(part_link(&a.name), part_link(&b.name))
                {
                    continue;
                }
                pairs.push(if a.body > b.body { (i, j) } else { (j, i) });
            }
        }
        pairs
    }

    /// Chain-length bounds of the distance of each part's core points from
    /// each joint axis, measured at `q = 0`. For a revolute joint `k` the
    /// origins of joints `k` and `k + 1` are both fixed in body `k + 1`, so
    /// their distance is constant; for a prismatic joint it grows by at most
    /// `|q_k|`, added at query time.
    fn with_reach(
        model: &Model,
        parts: Vec<(String, usize, PartShape, f64)>,
    ) -> Result<Vec<RobotPart>> {
        let n = model.dof();
        let mut data = Data::new(model);
        // o_k: world origin of joint k's frame before its motion (on its axis).
        let origins = joint_origins_at_zero(model, &mut data)?;
        Ok(parts
            .into_iter()
            .map(|(name, body, shape, radius)| {
                let vertices = match &shape {
                    PartShape::Capsule { from, to } => vec![*from, *to],
                    PartShape::Box {
                        placement,
                        half_extents,
                    } => box_corners(placement, half_extents),
                    PartShape::Hull { vertices } => vertices.clone(),
                };
                let mut reach = vec![0.0; n];
                if body > 0 {
                    // Distance of the farthest vertex from the last joint's origin…
                    let last = vertices
                        .iter()
                        .map(|v| {
                            (data.body_poses[body].transform_point(v) - origins[body - 1]).norm()
                        })
                        .fold(0.0, f64::max);
                    // …plus the chain of origins back to joint j.
                    let mut acc = last;
                    for j in (0..body).rev() {
                        reach[j] = acc;
                        if j > 0 {
                            acc += (origins[j] - origins[j - 1]).norm();
                        }
                    }
                }
                RobotPart {
                    name,
                    body,
                    shape,
                    radius,
                    vertices,
                    reach,
                }
            })
            .collect())
    }

    /// The robot parts (capsules, segments, boxes, then mesh hulls).
    pub fn parts(&self) -> &[RobotPart] {
        &self.parts
    }

    /// The self-collision pairs `(part, other)`, `part` on the deeper body;
    /// pair `P · M + s` is `self_pairs()[s]`.
    pub fn self_pairs(&self) -> &[(usize, usize)] {
        &self.self_pairs
    }

    /// A readable name of the pair whose clearance is `c`, e.g.
    /// `"part 'forearm_link#0' against obstacle[1] (sphere)"` or
    /// `"part 'wrist_3_link#0' against part 'upper_arm_link#0' (self-collision)"`.
    pub fn describe_pair(&self, c: &super::PairClearance) -> String {
        let m = self.obstacles.len();
        let name = |p: usize| self.parts.get(p).map_or("?", |p| p.name.as_str());
        if c.obstacle < m {
            format!(
                "part '{}' against obstacle[{}] ({})",
                name(c.part),
                c.obstacle,
                self.obstacles[c.obstacle].kind()
            )
        } else {
            let other = self
                .self_pairs
                .get(c.obstacle - m)
                .map_or(usize::MAX, |p| p.1);
            format!(
                "part '{}' against part '{}' (self-collision)",
                name(c.part),
                name(other)
            )
        }
    }

    /// The obstacles, in the order given.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Number of pairs: part × obstacle, then the self-collision pairs.
    pub fn pair_count(&self) -> usize {
        self.obstacle_pair_count() + self.self_pairs.len()
    }

    /// Number of part × obstacle pairs (the first pairs).
    pub fn obstacle_pair_count(&self) -> usize {
        self.parts.len() * self.obstacles.len()
    }

    /// `(part, obstacle)` of pair `k`; for a self-collision pair `s` the
    /// "obstacle" is `M + s` (see [`Scene`]).
    pub fn pair(&self, k: usize) -> (usize, usize) {
        let m = self.obstacles.len();
        let first = self.obstacle_pair_count();
        if k < first {
            (k / m, k % m)
        } else {
            (self.self_pairs[k - first].0, m + (k - first))
        }
    }

    /// The joints whose motion changes pair `(part, obstacle)`'s distance:
    /// those before the part's body for an obstacle pair; for a
    /// self-collision pair only those between the two bodies (the joints
    /// before both move them rigidly together).
    pub fn moving_joints(&self, part: usize, obstacle: usize) -> std::ops::Range<usize> {
        let last = self.parts[part].body.min(self.dof);
        let m = self.obstacles.len();
        if obstacle < m {
            0..last
        } else {
            let other = self.self_pairs[obstacle - m].1;
            self.parts[other].body.min(last)..last
        }
    }

    /// Number of joints of the model the scene was built for.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The sphere holding `part` (centre in its body frame, radius with the
    /// part's own): a query places it once per pose and bounds every pair
    /// of the part with it.
    #[inline]
    pub(crate) fn part_sphere(&self, part: usize) -> (Vector3<f64>, f64) {
        self.part_spheres[part]
    }

    /// The sphere holding `obstacle` (world frame; radius ∞ for a prism).
    #[inline]
    pub(crate) fn obstacle_sphere(&self, obstacle: usize) -> (Vector3<f64>, f64) {
        self.obstacle_spheres[obstacle]
    }

    /// The capsule holding mesh hull `part` (segment ends in its body
    /// frame, radius), `None` for the other parts.
    #[inline]
    pub(crate) fn hull_capsule(&self, part: usize) -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
        self.hull_capsules[part]
    }

    /// The bounding spheres (world centre, radius) of pair (`part`,
    /// `obstacle`)'s two sides after forward kinematics; the other side is
    /// an obstacle's or, for a self pair, the other part's.
    #[inline]
    fn pair_spheres(
        &self,
        data: &Data,
        part: usize,
        obstacle: usize,
    ) -> ((Vector3<f64>, f64), (Vector3<f64>, f64)) {
        let placed = |p: usize| {
            let (c, r) = &self.part_spheres[p];
            (data.body_poses[self.parts[p].body].transform_point(c), *r)
        };
        let m = self.obstacles.len();
        let other = if obstacle < m {
            self.obstacle_spheres[obstacle]
        } else {
            placed(self.self_pairs[obstacle - m].1)
        };
        (placed(part), other)
    }

    /// A lower bound of pair (`part`, `obstacle`)'s signed distance from
    /// bounding spheres (−∞ when none is known), after forward kinematics.
    #[inline]
    pub(crate) fn distance_lower_bound(&self, data: &Data, part: usize, obstacle: usize) -> f64 {
        let ((centre, r), (c2, r2)) = self.pair_spheres(data, part, obstacle);
        (centre - c2).norm() - r - r2
    }

    /// Whether pair (`part`, `obstacle`) involves a mesh hull or a box part,
    /// whose exact distance (GJK / EPA, or parry's projection) costs far
    /// more than its closed-form bound ([`Scene::capsule_bound`]).
    #[inline]
    pub(crate) fn pair_has_polytope(&self, part: usize, obstacle: usize) -> bool {
        let m = self.obstacles.len();
        let polytope = |p: usize| !matches!(self.parts[p].shape, PartShape::Capsule { .. });
        polytope(part) || (obstacle >= m && polytope(self.self_pairs[obstacle - m].1))
    }

    /// The shape that bounds `part` at the pose in `data`: a hull's
    /// bounding capsule, a box part's own box, a capsule part itself.
    #[inline]
    fn bound_shape(&self, data: &Data, part: usize) -> BoundShape {
        let p = &self.parts[part];
        let pose = &data.body_poses[p.body];
        match (&p.shape, self.hull_capsules[part]) {
            (_, Some((a, b, r))) => BoundShape::Capsule(
                pose.transform_point(&a).into(),
                pose.transform_point(&b).into(),
                r,
            ),
            (
                PartShape::Box {
                    placement,
                    half_extents,
                },
                _,
            ) => {
                let placed = pose.compose(placement);
                BoundShape::Box(OrientedBox::new(
                    placed.translation,
                    placed.rotation,
                    *half_extents,
                ))
            }
            (PartShape::Capsule { from, to }, _) => BoundShape::Capsule(
                pose.transform_point(from).into(),
                pose.transform_point(to).into(),
                p.radius,
            ),
            // Unreachable (every hull has its capsule); its sphere is a bound.
            (PartShape::Hull { .. }, None) => self.sphere_of(data, part),
        }
    }

    /// `part`'s bounding sphere at the pose in `data`, as a capsule.
    #[inline]
    fn sphere_of(&self, data: &Data, part: usize) -> BoundShape {
        let (c, r) = &self.part_spheres[part];
        let c: Point3<f64> = data.body_poses[self.parts[part].body]
            .transform_point(c)
            .into();
        BoundShape::Capsule(c, c, *r)
    }

    /// A lower bound of pair (`part`, `obstacle`)'s signed distance after
    /// forward kinematics, closed form: for a pair with a mesh hull, the
    /// larger of the bounding spheres' and the bounding capsules' signed
    /// distance (a solid's signed distance only falls when it grows, so
    /// either is a bound); the spheres' alone for the other pairs.
    pub(crate) fn pair_lower_bound(&self, data: &Data, part: usize, obstacle: usize) -> f64 {
        let spheres = self.distance_lower_bound(data, part, obstacle);
        match self.capsule_bound(data, part, obstacle) {
            Some(c) => spheres.max(c.distance),
            None => spheres,
        }
    }

    /// Whether [`Scene::pair_lower_bound`] is at least `level`, computing
    /// the bounding shapes' distance only when the spheres' does not
    /// already reach it (the same answer: the bound is the larger of the two).
    #[inline]
    pub(crate) fn pair_bound_reaches(
        &self,
        data: &Data,
        part: usize,
        obstacle: usize,
        level: f64,
    ) -> bool {
        self.distance_lower_bound(data, part, obstacle) >= level
            || self
                .capsule_bound(data, part, obstacle)
                .is_some_and(|c| c.distance >= level)
    }

    /// The signed distance between the bounding shapes of a pair with a
    /// mesh hull or a box part ([`Scene::pair_has_polytope`]), with witness
    /// points and normal as a [`PairClearance`]: a lower bound of the pair's
    /// distance whose gradient `−nᵀ·J_p` at the robot witness is exact for
    /// the bound. A hull is bounded by its capsule, a capsule part is
    /// itself, a box part is itself against a point, a segment or a capsule
    /// (the closed-form segment–box kernel) and its bounding sphere against
    /// a plate, a box or another box. `None` for the other pairs and
    /// against a prism.
    pub(crate) fn capsule_bound(
        &self,
        data: &Data,
        part: usize,
        obstacle: usize,
    ) -> Option<PairClearance> {
        if !self.pair_has_polytope(part, obstacle) {
            return None;
        }
        let m = self.obstacles.len();
        // The contact of the two bounding shapes, the second's radius, and
        // whether the kernel saw them in the other order (a box part meets
        // a segment as `segment_box(segment, box)`).
        let (c, r_other, flipped, r_part) = if obstacle < m {
            let (core, r_obstacle) = &self.cores[obstacle];
            match (self.bound_shape(data, part), core) {
                (BoundShape::Box(g), ObstacleCore::Point(p)) => {
                    (segment_box(p, p, &g), *r_obstacle, true, 0.0)
                }
                (BoundShape::Box(g), ObstacleCore::Segment(o)) => {
                    (segment_box(&o.a, &o.b, &g), *r_obstacle, true, 0.0)
                }
                (BoundShape::Box(_), ObstacleCore::Prism(_)) => return None,
                (shape, core) => {
                    // A box part against a plate or a box: its sphere.
                    let BoundShape::Capsule(a, b, r) = (match shape {
                        BoundShape::Box(_) => self.sphere_of(data, part),
                        capsule => capsule,
                    }) else {
                        unreachable!("sphere_of is a capsule")
                    };
                    let c = match core {
                        ObstacleCore::Point(p) => segment_point(&a, &b, p),
                        ObstacleCore::Segment(o) => segment_segment(&a, &b, &o.a, &o.b),
                        ObstacleCore::Parallelogram(g) => segment_parallelogram(&a, &b, g),
                        ObstacleCore::Cuboid(g, ..) => segment_box(&a, &b, g),
                        ObstacleCore::Prism(_) => return None,
                    };
                    (c, *r_obstacle, false, r)
                }
            }
        } else {
            let other = self.self_pairs[obstacle - m].1;
            match (self.bound_shape(data, part), self.bound_shape(data, other)) {
                (BoundShape::Capsule(a, b, r), BoundShape::Capsule(c, d, r2)) => {
                    (segment_segment(&a, &b, &c, &d), r2, false, r)
                }
                (BoundShape::Capsule(a, b, r), BoundShape::Box(g)) => {
                    (segment_box(&a, &b, &g), 0.0, false, r)
                }
                (BoundShape::Box(g), BoundShape::Capsule(c, d, r2)) => {
                    (segment_box(&c, &d, &g), r2, true, 0.0)
                }
                (BoundShape::Box(_), BoundShape::Box(_)) => {
                    let (BoundShape::Capsule(a, _, r), BoundShape::Capsule(c, _, r2)) =
                        (self.sphere_of(data, part), self.sphere_of(data, other))
                    else {
                        unreachable!("sphere_of is a capsule")
                    };
                    (segment_point(&a, &a, &c), r2, false, r)
                }
            }
        };
        Some(if flipped {
            // The kernel's robot side is the other solid, its obstacle side
            // the part: swap the witnesses and turn the normal around.
            PairClearance {
                part,
                obstacle,
                distance: c.dist - r_other,
                witness_robot: c.obstacle.coords,
                witness_obstacle: c.robot.coords + c.normal * r_other,
                normal: -c.normal,
            }
        } else {
            PairClearance {
                part,
                obstacle,
                distance: c.dist - r_part - r_other,
                witness_robot: c.robot.coords + c.normal * r_part,
                witness_obstacle: c.obstacle.coords - c.normal * r_other,
                normal: c.normal,
            }
        })
    }

    pub(crate) fn core(&self, obstacle: usize) -> &(ObstacleCore, f64) {
        &self.cores[obstacle]
    }

    /// Checks that the scene was built for a model with `model.dof()` joints
    /// and as many parts.
    pub(crate) fn check_model(&self, model: &Model) -> Result<()> {
        if model.dof() != self.dof
            || model.capsules.len() + model.boxes.len() + model.meshes.len() > self.parts.len()
        {
            return Err(Error::invalid(
                "scene",
                "was built for another model (joint or part count differs)",
            ));
        }
        Ok(())
    }

    /// After forward kinematics: checks that every body carrying a part has
    /// a finite pose within the supported workspace (the kernels square
    /// coordinates; a runaway prismatic joint must be an error, not NaN).
    pub(crate) fn check_poses(&self, data: &Data) -> Result<()> {
        for p in &self.parts {
            let pose = &data.body_poses[p.body];
            let t = pose.translation;
            if !(t
                .iter()
                .all(|x| x.is_finite() && x.abs() <= MAX_WORLD_COORDINATE)
                && pose.rotation.iter().all(|x| x.is_finite()))
            {
                return Err(Error::invalid(
                    "q",
                    format!(
                        "puts link {} (part '{}') at {:?}, outside the supported workspace (±{MAX_WORLD_COORDINATE:e} m)",
                        p.body,
                        p.name,
                        t.as_slice()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The world core of `part` after forward kinematics.
    #[inline]
    pub(crate) fn robot_core(&self, data: &Data, part: usize) -> RobotCore<'_> {
        let p = &self.parts[part];
        let pose = &data.body_poses[p.body];
        match &p.shape {
            PartShape::Capsule { from, to } => RobotCore::Segment(Segment::new(
                pose.transform_point(from).into(),
                pose.transform_point(to).into(),
            )),
            PartShape::Box {
                placement,
                half_extents,
            } => RobotCore::Cuboid(
                Cuboid::new(*half_extents),
                pose.compose(placement).to_isometry(),
            ),
            PartShape::Hull { .. } => match &self.hulls[part] {
                Some(hull) => RobotCore::Hull(hull, pose.to_isometry()),
                None => unreachable!("every hull part has its hull"),
            },
        }
    }

    /// Whether the scene has a pair with a mesh hull or a box part, or a
    /// self-collision pair: a pose of the motion checks then costs GJK
    /// calls, and [`super::motion_clearance`] bounds its parts' motion at
    /// each pose ([`PlacedBound::axis_distance`]) instead of by the constant chain
    /// lengths alone. A scene of capsules only (the PUMA's) keeps the chain
    /// lengths: its poses, and so its plans, stay as they were.
    pub(crate) fn has_costly_pairs(&self) -> bool {
        !self.self_pairs.is_empty()
            || self
                .parts
                .iter()
                .any(|p| !matches!(p.shape, PartShape::Capsule { .. }))
    }

    /// After forward kinematics: the capsule that holds `part` in world
    /// coordinates (a hull's bounding capsule, otherwise the part's bounding
    /// sphere as a capsule of length 0), for [`PlacedBound::axis_distance`].
    #[inline]
    pub(crate) fn placed_bound(&self, data: &Data, part: usize) -> PlacedBound {
        let pose = &data.body_poses[self.parts[part].body];
        match &self.hull_capsules[part] {
            Some((a, b, r)) => PlacedBound {
                ends: [pose.transform_point(a), pose.transform_point(b)],
                radius: *r,
            },
            None => {
                let (c, r) = &self.part_spheres[part];
                let c = pose.transform_point(c);
                PlacedBound {
                    ends: [c, c],
                    radius: *r,
                }
            }
        }
    }

    /// The prismatic joints `k` that lie in part `part`'s chain after joint
    /// `j` add at most `|q_k|` to its reach (see [`Scene::with_reach`]).
    pub(crate) fn reach_at(&self, model: &Model, part: usize, j: usize, q_abs_max: &[f64]) -> f64 {
        let p = &self.parts[part];
        let mut r = p.reach[j];
        for k in j..p.body {
            if model.joints[k].kind == JointKind::Prismatic {
                r += q_abs_max[k];
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithm::forward_kinematics;
    use crate::collision::pair_clearance;

    /// The closed-form bound of every pair (hull pairs by capsules, box
    /// parts by themselves or their spheres, the rest by spheres) never
    /// exceeds the exact signed distance, apart or overlapping, on the UR5
    /// and the Panda among every obstacle kind.
    #[test]
    fn pair_lower_bounds_never_exceed_the_exact_distance() {
        let mut obstacles = crate::test_support::arm_obstacles();
        obstacles.push(Obstacle::Plate {
            vertices: [
                Vector3::new(-0.6, -0.6, 0.3),
                Vector3::new(0.6, -0.6, 0.3),
                Vector3::new(-0.6, 0.6, 0.35),
            ],
            half_thickness: 0.01,
        });
        for model in [Model::ur5(), Model::panda()] {
            let scene = Scene::new(&model, &obstacles).unwrap();
            let mut data = Data::new(&model);
            let (mut tight, mut negative) = (0, 0);
            for k in 0..60 {
                let q: Vec<f64> = (0..model.dof())
                    .map(|i| 1.6 * (0.41 * i as f64 + 1.7 * k as f64).sin())
                    .collect();
                forward_kinematics(&model, &mut data, &q).unwrap();
                for p in 0..scene.pair_count() {
                    let (part, obstacle) = scene.pair(p);
                    let exact = pair_clearance(&scene, &data, part, obstacle).distance;
                    let bound = scene.pair_lower_bound(&data, part, obstacle);
                    assert!(
                        bound <= exact + 1e-9,
                        "{}: bound {bound} > exact {exact} at {q:?}",
                        scene.describe_pair(&pair_clearance(&scene, &data, part, obstacle))
                    );
                    if scene.pair_has_polytope(part, obstacle) {
                        tight += usize::from(exact - bound < 0.05);
                        negative += usize::from(exact < 0.0);
                    }
                }
            }
            // The bound is useful (often within 5 cm) and overlaps were met.
            assert!(tight > 100 && negative > 10, "{tight} {negative}");
        }
    }
}
