//! The PUMA's ten-obstacle test scene of mixed kinds (3 spheres, 2
//! cylinders, 1 capsule, 2 plates, 2 boxes), shared by the collision tests
//! and the collision bench (which includes this file by path).

use adjconf::collision::Obstacle;
use nalgebra::Vector3 as V;

/// Ten obstacles of every kind around the PUMA 560; the floor plate is
/// penetrated by many poses, so the overlapping kernels are exercised too.
pub fn mixed_obstacles() -> Vec<Obstacle> {
    vec![
        Obstacle::Sphere {
            center: V::new(0.5, 0.1, 0.4),
            radius: 0.08,
        },
        Obstacle::Sphere {
            center: V::new(0.3, -0.5, 0.8),
            radius: 0.05,
        },
        Obstacle::Sphere {
            center: V::new(-0.4, 0.3, 0.2),
            radius: 0.1,
        },
        Obstacle::Cylinder {
            from: V::new(0.6, -0.6, 0.0),
            to: V::new(0.6, -0.6, 1.2),
            radius: 0.04,
        },
        Obstacle::Capsule {
            from: V::new(-0.5, -0.5, 0.9),
            to: V::new(0.5, -0.4, 1.0),
            radius: 0.03,
        },
        Obstacle::Cylinder {
            from: V::new(0.2, 0.6, 0.1),
            to: V::new(0.7, 0.5, 0.3),
            radius: 0.05,
        },
        Obstacle::Plate {
            vertices: [
                V::new(0.5, -0.45, 0.7),
                V::new(0.5, -0.28, 0.7),
                V::new(0.62, -0.45, 0.56),
            ],
            half_thickness: 0.01,
        },
        Obstacle::Plate {
            vertices: [
                V::new(-0.8, -0.8, -0.05),
                V::new(0.8, -0.8, -0.05),
                V::new(-0.8, 0.8, -0.05),
            ],
            half_thickness: 0.02,
        },
        Obstacle::Box {
            center: V::new(0.5, 0.5, 0.2),
            half_extents: V::new(0.1, 0.1, 0.2),
            rpy: [0.0, 0.0, 0.3],
        },
        Obstacle::Box {
            center: V::new(-0.3, -0.6, 0.5),
            half_extents: V::new(0.05, 0.2, 0.1),
            rpy: [0.4, -0.2, 1.0],
        },
    ]
}
