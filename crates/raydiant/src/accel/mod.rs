//! Acceleration structures: the lecture's last topic. Testing every object against every ray costs
//! `O(n)` per ray; a bounding volume hierarchy cuts that to about `O(log n)`.

pub mod bvh;
pub mod simd;

pub use bvh::{Bvh, RayInv};
