//! Closed-form signed distances between a segment core (every link capsule)
//! and each obstacle core: a point, a segment, a flat parallelogram, a
//! cuboid. They allocate nothing and iterate nothing that depends on a
//! tolerance, which is what makes the clearance query cheap (GJK and EPA
//! spent most of its time on these pairs).
//!
//! Two rules cover every kernel:
//!
//! - **Apart**: the closest points are found directly (projections, the
//!   closest points of two segments, a one-parameter convex minimisation
//!   for the cuboid), and the normal is the unit vector between them.
//! - **Overlapping** (or touching): the cores' difference `D = O − S`
//!   (obstacle core minus segment) is a convex polytope containing the
//!   origin, and the penetration depth is the distance from the origin to
//!   its boundary, `min_m h_D(m)` over the normals `m` of its facets, with
//!   `h_D(m) = max_{y∈O} m·y − min_{x∈S} m·x`. A segment has no faces, so
//!   the facets of `D` are the obstacle's faces and the cross products of
//!   its edges with the segment: six candidates for a parallelogram, twelve
//!   for a cuboid. The robot leaves along the best `m` (so the normal, from
//!   robot to obstacle, is `−m`), and the witnesses are the closest points
//!   once the segment has been pushed out by the depth (the pushed segment
//!   touches the obstacle, where the "apart" rule is exact).
//!
//! A segment lying in a plate's plane is the one flat overlap: `D` is then a
//! planar set, the depth is 0 and the plate's normal is a facet normal. This
//! is where EPA, which needs a volume, used to give up.

mod cuboid;
pub(crate) mod epa;
pub(crate) mod gjk;
mod parallelogram;
mod polytope;
mod segment;

pub(crate) use cuboid::{segment_box, OrientedBox};
pub(crate) use parallelogram::{segment_parallelogram, Parallelogram};
pub(crate) use polytope::{
    box_face_penetration, box_penetration, BoxFacets, BoxLike, FacetScratch, Facets, Overlap,
};
pub(crate) use segment::{
    any_normal, segment_point, segment_point_distance, segment_segment, segment_segment_distance,
};

use nalgebra::{Point3, Vector3};

/// Signed distance between two cores, world frame: `dist` is negative when
/// the cores overlap; `normal` points from the robot core towards the
/// obstacle core; `(obstacle − robot)·normal = dist`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CoreContact {
    pub dist: f64,
    pub robot: Point3<f64>,
    pub obstacle: Point3<f64>,
    pub normal: Vector3<f64>,
}

/// Core distances at or below this (m) count as touching: the direction
/// between the closest points is then rounding noise, so the normal comes
/// from the overlap rule instead.
const TOUCHING: f64 = 1e-14;

impl CoreContact {
    /// The contact of two disjoint cores from their closest points, or
    /// `None` when the points (nearly) coincide and give no direction.
    fn apart(robot: Point3<f64>, obstacle: Point3<f64>) -> Option<CoreContact> {
        let along = obstacle - robot;
        let dist = along.norm();
        (dist > TOUCHING).then(|| CoreContact {
            dist,
            robot,
            obstacle,
            normal: along * (1.0 / dist),
        })
    }

    /// The contact of overlapping cores that the robot leaves by moving
    /// `depth` along the unit `escape` (so the obstacle lies towards
    /// `−escape`), with witnesses `robot` and `obstacle` that differ by
    /// `depth · escape`.
    fn penetrating(
        depth: f64,
        escape: Vector3<f64>,
        robot: Point3<f64>,
        obstacle: Point3<f64>,
    ) -> CoreContact {
        CoreContact {
            dist: -depth,
            robot,
            obstacle,
            normal: -escape,
        }
    }
}
