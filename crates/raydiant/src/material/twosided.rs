//! Two-sided materials: one material on the side a surface's geometric normal points to and
//! another on the back (a playing card, a leaf with two faces; Mitsuba's `twosided` with two
//! BSDFs). raydiant's opaque BSDFs already reflect on whichever side a ray arrives, with the
//! shading normal turned toward it, so a two-sided material only chooses which one applies.

/// The material for a ray arriving on the front (`front_face`) or the back.
#[inline]
pub fn two_sided_pick(front: u32, back: u32, front_face: bool) -> u32 {
    if front_face {
        front
    } else {
        back
    }
}
