//! The lecture's pinhole camera, one ray from the eye through each pixel of the image plane, and the
//! distribution ray tracer's additions: a thin lens (depth of field) and a shutter interval during
//! which the camera may move (motion blur).

use crate::math::{Ray, Vec3};

/// How a camera maps the image plane to rays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// The lecture's camera: rays from the eye through the image plane at distance 1, whose
    /// half-width is `tan(fov / 2)`.
    Perspective,
    /// Parallel rays along the view direction, from the plane through the eye perpendicular to
    /// it (an architect's elevation): no perspective, objects keep their size with distance.
    Orthographic {
        /// Half the image's width in scene units: the unit of the screen window (for the
        /// perspective camera, `tan(fov / 2)`).
        half_width: f32,
    },
}

/// `f = tan(fov / 2)`: half the image plane's width at distance 1.
fn half_fov_tan(fov_degrees: f32) -> f32 {
    (fov_degrees.to_radians() * 0.5).tan()
}

/// A pinhole camera placed by position, look-at point and up vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// The eye: where every pinhole ray starts.
    pub position: Vec3,
    /// Unit vectors: where the camera looks, and the image plane's right and up directions.
    pub forward: Vec3,
    /// The image plane's right, a unit vector.
    pub right: Vec3,
    /// The image plane's up, a unit vector.
    pub up: Vec3,
    /// Horizontal field of view, in degrees (of a perspective camera).
    pub fov_degrees: f32,
    /// Perspective or orthographic.
    pub projection: Projection,
    /// The part of the image plane the image covers, `[x_min, x_max, y_min, y_max]`, in units of
    /// `f = tan(fov / 2)` (pbrt's `screenwindow`). `None`: `[-1, 1]` horizontally and
    /// `[-h/w, h/w]` vertically, the lecture's camera.
    pub screen_window: Option<[f32; 4]>,
    /// Radius of the lens aperture; 0 is a pinhole (everything sharp).
    pub lens_radius: f32,
    /// Distance along the view direction of the plane in focus.
    pub focus_distance: f32,
    /// The shutter opens and closes at these times; rays sample times uniformly between, and carry
    /// their place in the interval (0 at the open, 1 at the close). Equal times: no motion blur.
    pub shutter: [f32; 2],
    /// Where the camera is when the shutter closes, `(position, look_at, up)`, if it moves.
    pub motion_end: Option<(Vec3, Vec3, Vec3)>,
    /// The clipping planes, `[near, far]`: distances along the view direction between which
    /// camera rays find surfaces (Mitsuba's `near_clip` and `far_clip`). A camera ray starts
    /// on the near plane and ends on the far one; what lies outside is not seen (though it
    /// still casts shadows and reflects). `[0, inf]`: everything.
    pub clip: [f32; 2],
    /// `(position, look_at, up)` when the shutter opens (kept to interpolate the motion).
    start: (Vec3, Vec3, Vec3),
    /// `[fov_degrees, tan(fov / 2)]` as of construction: the tangent is what every camera ray
    /// needs (a `tanf` per ray was 2% of a Whitted render); [`Camera::unit`] recomputes it if
    /// `fov_degrees` has been changed since.
    tan_half_fov: [f32; 2],
}

/// Why a camera cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CameraError {
    /// `look_at` equals `position`: there is no view direction.
    LookAtIsPosition,
    /// `up` is parallel to the view direction (or zero): no image plane can be oriented.
    UpParallelToView,
    /// The field of view is not between 0 and 180 degrees.
    BadFov,
    /// `look_at - position` overflows `f32`: the two are too far apart to make a direction of.
    TooFarApart,
}

impl std::error::Error for CameraError {}

impl std::fmt::Display for CameraError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            CameraError::LookAtIsPosition => "look_at is the camera's position: no view direction",
            CameraError::UpParallelToView => "up is parallel to the view direction",
            CameraError::BadFov => "fov must be between 0 and 180 degrees (exclusive)",
            CameraError::TooFarApart => {
                "position and look_at are too far apart: their difference overflows a 32-bit float"
            }
        })
    }
}

impl Camera {
    /// The camera at `position` looking at `look_at`, with `up` (need not be perpendicular to the
    /// view) giving the image's vertical, and a horizontal field of view `fov_degrees`.
    pub fn look_at(
        position: Vec3,
        look_at: Vec3,
        up: Vec3,
        fov_degrees: f32,
    ) -> Result<Camera, CameraError> {
        let to = look_at - position;
        if !to.is_finite() {
            return Err(CameraError::TooFarApart);
        }
        // a vector so long that its squared length overflows is divided by its largest
        // component first (only then: that division would round every other direction a little)
        let tame = |v: Vec3| {
            if v.length_squared().is_finite() {
                v
            } else {
                v / v.abs().max_element()
            }
        };
        if to == Vec3::ZERO {
            return Err(CameraError::LookAtIsPosition);
        }
        let forward = tame(to).normalize_or_zero();
        if up == Vec3::ZERO || !up.is_finite() {
            return Err(CameraError::UpParallelToView);
        }
        let right = forward.cross(tame(up)).normalize_or_zero();
        if right == Vec3::ZERO || !right.is_finite() {
            return Err(CameraError::UpParallelToView);
        }
        if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
            return Err(CameraError::BadFov);
        }
        Ok(Camera {
            position,
            forward,
            right,
            up: right.cross(forward),
            fov_degrees,
            projection: Projection::Perspective,
            screen_window: None,
            lens_radius: 0.0,
            focus_distance: 1.0,
            shutter: [0.0, 0.0],
            motion_end: None,
            clip: [0.0, f32::INFINITY],
            start: (position, look_at, up),
            tan_half_fov: [fov_degrees, half_fov_tan(fov_degrees)],
        })
    }

    /// Sets the horizontal field of view, in degrees (what assigning `fov_degrees` does, with
    /// the tangent every ray needs computed once here rather than per ray).
    pub fn set_fov_degrees(&mut self, fov_degrees: f32) {
        self.fov_degrees = fov_degrees;
        self.tan_half_fov = [fov_degrees, half_fov_tan(fov_degrees)];
    }

    /// `(position, look_at, up)` as the camera was placed (what [`Camera::look_at`] was given).
    pub fn placement(&self) -> (Vec3, Vec3, Vec3) {
        self.start
    }

    /// The same camera moved so that at the shutter's close it is at `position`, looking at
    /// `look_at`; positions in between are interpolated linearly.
    pub fn moving_to(
        mut self,
        position: Vec3,
        look_at: Vec3,
        up: Vec3,
    ) -> Result<Camera, CameraError> {
        Camera::look_at(position, look_at, up, self.fov_degrees)?;
        self.motion_end = Some((position, look_at, up));
        Ok(self)
    }

    /// A camera ray for the raster position `(x, y)`: through a point of the lens (`lens` in
    /// `[0, 1)^2`, mapped to the aperture disk) at the moment `time_u` (in `[0, 1)`) of the shutter.
    ///
    /// Thin lens: every ray through the pixel's point on the plane in focus meets there, whatever
    /// the lens point: that point is `o + d (focus_distance / (d . forward))` for the pinhole ray
    /// `d`, and the ray leaves the lens point toward it. Points off that plane spread over a circle
    /// of confusion of diameter `2 lens_radius |z - focus| / focus` at distance `z`.
    ///
    /// Clipping planes: every ray leaves a point of the plane through the eye perpendicular to
    /// the view (the eye, a lens point, an orthographic ray's start), so a ray of direction `d`
    /// reaches depth `z` along the view at `t = z / (d . forward)`. It starts at the near
    /// plane's `t` and reaches as far as the far plane's.
    #[inline]
    pub fn generate_ray(
        &self,
        width: u32,
        height: u32,
        x: f32,
        y: f32,
        lens: (f32, f32),
        time_u: f32,
    ) -> Ray {
        // the ray's time is its place in the shutter interval, from 0 (open) to 1 (close)
        let time = if self.shutter[1] > self.shutter[0] {
            time_u
        } else {
            0.0
        };
        let moved = self.moved(time_u);
        let cam = moved.as_ref().unwrap_or(self);
        let pinhole = cam.ray(width, height, x, y);
        let ray = if self.lens_radius <= 0.0 {
            pinhole
        } else {
            let focus = pinhole.o + pinhole.d * (self.focus_distance / pinhole.d.dot(cam.forward));
            let (lx, ly) = crate::math::concentric_disk(lens.0, lens.1);
            let o = pinhole.o + (cam.right * lx + cam.up * ly) * self.lens_radius;
            Ray::new(o, (focus - o).normalize())
        };
        self.clipped(ray, cam.forward).at_time(time)
    }

    /// The camera where it is at the moment `s` (0 to 1) of the shutter, if it moves then.
    fn moved(&self, s: f32) -> Option<Camera> {
        let (p1, l1, u1) = self.motion_end?;
        if self.shutter[1] <= self.shutter[0] {
            return None;
        }
        let (p0, l0, u0) = self.start;
        let mut c = Camera::look_at(
            p0.lerp(p1, s),
            l0.lerp(l1, s),
            u0.lerp(u1, s),
            self.fov_degrees,
        )
        .ok()?;
        c.screen_window = self.screen_window;
        c.projection = self.projection;
        Some(c)
    }

    /// Where a ray made by [`Camera::generate_ray`] left the plane through the eye (the eye, a
    /// lens point): its origin, unless a near clipping plane moved that forward. Light
    /// transport that measures distances from the camera (bidirectional methods) starts here.
    pub fn ray_start(&self, ray: &Ray) -> Vec3 {
        if self.clip[0] <= 0.0 {
            return ray.o;
        }
        let moved = self.moved(ray.time);
        let forward = moved.as_ref().unwrap_or(self).forward;
        ray.o - ray.d * (self.clip[0] / ray.d.dot(forward))
    }

    /// `ray` between the clipping planes, for the view direction `forward`.
    #[inline]
    fn clipped(&self, mut ray: Ray, forward: Vec3) -> Ray {
        let [near, far] = self.clip;
        if near > 0.0 || far < f32::INFINITY {
            let inv_z = 1.0 / ray.d.dot(forward);
            let t_near = near * inv_z;
            ray.o += ray.d * t_near;
            ray.t_max = far * inv_z - t_near;
        }
        ray
    }

    /// Whether the point `p` lies between the clipping planes, seen from the eye `from` (the
    /// eye or a lens point).
    #[inline]
    pub fn within_clip(&self, from: Vec3, p: Vec3) -> bool {
        let z = (p - from).dot(self.forward);
        z >= self.clip[0] && z <= self.clip[1]
    }

    /// A ray through the raster position `(x, y)`, with `x` in `[0, w]` from the left and `y` in
    /// `[0, h]` from the top; a pixel's centre is `(i + 0.5, j + 0.5)`.
    ///
    /// The lecture's formulas, with `f = tan(fov / 2)`:
    /// `d_x(x) = (2x - res_x) f / res_x` and `d_y(y) = aspect (2 f y / res_y - f) = (2y - res_y) f / res_x`,
    /// and the ray `P = O + t (d_x, d_y, 1)` in camera coordinates. Here `y` counts down from the top,
    /// so `d_y` changes sign, and the camera frame maps `(d_x, d_y, 1)` to `d_x right + d_y up + forward`.
    /// A screen window generalises the `[-1, 1]` range of `2x / res_x - 1` to `[x_min, x_max]`.
    ///
    /// An orthographic camera takes the same `(d_x, d_y)`, with `f` its half-width, as a point
    /// of the plane through the eye: the ray `P = O + d_x right + d_y up + t forward`.
    #[inline]
    pub fn ray(&self, width: u32, height: u32, x: f32, y: f32) -> Ray {
        let f = self.unit();
        let (w, h) = (width as f32, height as f32);
        let (dx, dy) = match self.screen_window {
            None => ((2.0 * x - w) * f / w, (h - 2.0 * y) * f / w),
            Some([x0, x1, y0, y1]) => ((x0 + (x1 - x0) * x / w) * f, (y1 - (y1 - y0) * y / h) * f),
        };
        let across = self.right * dx + self.up * dy;
        match self.projection {
            Projection::Perspective => Ray::new(self.position, (across + self.forward).normalize()),
            Projection::Orthographic { .. } => Ray::new(self.position + across, self.forward),
        }
    }
}

/// What the camera sees of light arriving from a point: for light paths (a light tracer,
/// bidirectional path tracing) that add their light to the pixel they reach.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportanceSample {
    /// The unit direction from the point to the lens point.
    pub wi: Vec3,
    /// The distance from the point to the lens point.
    pub dist: f32,
    /// The lens point.
    pub lens_point: Vec3,
    /// Where the segment from the lens point to the point crosses the near clipping plane
    /// (the lens point when there is none): the segment from the point to here must be clear,
    /// as a camera ray finds only what lies beyond the near plane.
    pub near_point: Vec3,
    /// The camera's importance `W_e` for the ray from the lens point toward the point.
    pub we: f32,
    /// The density of the lens point, over solid angle seen from the point.
    pub pdf: f32,
    /// The raster position `(x, y)` the ray reaches, in `[0, w] x [0, h]`.
    pub raster: (f32, f32),
}

impl Camera {
    /// The half-width `f` that the screen window is measured in: `tan(fov / 2)`, or an
    /// orthographic camera's half-width.
    #[inline]
    fn unit(&self) -> f32 {
        match self.projection {
            Projection::Perspective => {
                let [fov, tan] = self.tan_half_fov;
                if fov.to_bits() == self.fov_degrees.to_bits() {
                    tan
                } else {
                    half_fov_tan(self.fov_degrees)
                }
            }
            Projection::Orthographic { half_width } => half_width,
        }
    }

    /// The screen window for a `w x h` image, in units of [`Camera::unit`].
    fn window(&self, w: f32, h: f32) -> [f32; 4] {
        self.screen_window.unwrap_or([-1.0, 1.0, -h / w, h / w])
    }

    /// The raster position `(x, y)` where the pinhole ray toward direction `d` (world, any
    /// length) crosses the image plane, inverting [`Camera::ray`]: `d_x = (d . right) /
    /// (d . forward)` and `d_y` likewise are the plane's coordinates at distance 1. `None`
    /// behind the camera or outside the image.
    pub fn raster_of_direction(&self, width: u32, height: u32, d: Vec3) -> Option<(f32, f32)> {
        let z = d.dot(self.forward);
        if !(z > 0.0) || self.projection != Projection::Perspective {
            return None;
        }
        let f = self.unit();
        let (dx, dy) = (d.dot(self.right) / z / f, d.dot(self.up) / z / f);
        let (w, h) = (width as f32, height as f32);
        let [x0, x1, y0, y1] = self.window(w, h);
        let x = (dx - x0) / (x1 - x0) * w;
        let y = (y1 - dy) / (y1 - y0) * h;
        ((0.0..=w).contains(&x) && (0.0..=h).contains(&y)).then_some((x, y))
    }

    /// The importance `W_e` of the perspective camera for a ray leaving it in direction `d`
    /// (unit) through the image: `1 / (A cos^4 theta)` for a pinhole, over the lens's area
    /// `pi r^2` for a thin lens, with `A` the image's area on the plane at distance 1 and
    /// `theta` the angle to the view direction. It is normalised so that over the image,
    /// `int W_e cos theta dw = 1` (on the plane `dw = cos^3 theta dA`), as a pixel's filter
    /// weights are: a light path's contribution is what a camera path's would be.
    pub fn importance(&self, width: u32, height: u32, d: Vec3) -> f32 {
        if self.raster_of_direction(width, height, d).is_none() {
            return 0.0;
        }
        let cos = d.dot(self.forward);
        let lens = if self.lens_radius > 0.0 {
            std::f32::consts::PI * self.lens_radius * self.lens_radius
        } else {
            1.0
        };
        1.0 / (self.plane_area(width, height) * lens * cos * cos * cos * cos)
    }

    /// The image's area on the plane at distance 1.
    fn plane_area(&self, width: u32, height: u32) -> f32 {
        let f = self.unit();
        let [x0, x1, y0, y1] = self.window(width as f32, height as f32);
        ((x1 - x0) * f * (y1 - y0) * f).abs()
    }

    /// The densities with which [`Camera::generate_ray`] draws a ray leaving in direction `d`:
    /// `(pdf_pos, pdf_dir)`, the lens point's over the lens's area (1 for a pinhole) and the
    /// direction's over solid angle, `1 / (A cos^3 theta)`. 0 outside the image.
    pub fn pdf_we(&self, width: u32, height: u32, d: Vec3) -> (f32, f32) {
        if self.raster_of_direction(width, height, d).is_none() {
            return (0.0, 0.0);
        }
        let cos = d.dot(self.forward);
        let pdf_pos = if self.lens_radius > 0.0 {
            1.0 / (std::f32::consts::PI * self.lens_radius * self.lens_radius)
        } else {
            1.0
        };
        (
            pdf_pos,
            1.0 / (self.plane_area(width, height) * cos * cos * cos),
        )
    }

    /// The camera seen from the point `p`: a lens point (`u` on the aperture), the importance
    /// of the ray from it to `p`, its density over solid angle from `p`, and the pixel it
    /// reaches (through the thin lens, the pixel whose pinhole ray crosses the focus plane where
    /// the ray from the lens point to `p` does). `None` outside the image or the clipping
    /// planes, or for an
    /// orthographic camera (whose rays no point's light can be aimed into), at the shutter's
    /// open.
    pub fn sample_importance(
        &self,
        width: u32,
        height: u32,
        p: Vec3,
        u: (f32, f32),
    ) -> Option<ImportanceSample> {
        let (lx, ly) = crate::math::concentric_disk(u.0, u.1);
        let lens_point = self.position + (self.right * lx + self.up * ly) * self.lens_radius;
        let to = p - lens_point;
        let dist = to.length();
        // (a point outside the clipping planes is one no camera ray sees)
        if !(dist > 0.0) || !self.within_clip(lens_point, p) {
            return None;
        }
        let d = to / dist;
        // the pinhole ray through the same point of the focus plane
        let pinhole = if self.lens_radius > 0.0 {
            let focus = lens_point + d * (self.focus_distance / d.dot(self.forward));
            focus - self.position
        } else {
            d
        };
        let raster = self.raster_of_direction(width, height, pinhole)?;
        let we = self.importance(width, height, pinhole.normalize());
        let cos = d.dot(self.forward);
        let lens_area = if self.lens_radius > 0.0 {
            std::f32::consts::PI * self.lens_radius * self.lens_radius
        } else {
            1.0
        };
        // the lens point's area density seen from p as a solid angle density: d^2 / (cos A)
        let pdf = dist * dist / (cos * lens_area);
        Some(ImportanceSample {
            wi: -d,
            dist,
            lens_point,
            // (within a near plane at depth > 0, cos > 0)
            near_point: if self.clip[0] > 0.0 {
                lens_point + d * (self.clip[0] / cos)
            } else {
                lens_point
            },
            we,
            pdf,
            raster,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn importance_integrates_to_one_over_the_image_and_rasters_invert_rays() {
        for window in [None, Some([-0.5, 1.5, -0.3, 0.9])] {
            let mut c = cam();
            c.screen_window = window;
            let (w, h) = (80, 50);
            // over the image: int W_e cos dw, by the raster grid (each pixel's solid angle from
            // its pinhole ray: cos^3 dA with dA the pixel's area on the plane at distance 1)
            let pixel_area = c.plane_area(w, h) / (w * h) as f32;
            let mut sum = 0.0f64;
            let n = 4;
            for y in 0..h * n {
                for x in 0..w * n {
                    let (px, py) = ((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
                    let r = c.ray(w, h, px, py);
                    let cos = r.d.dot(c.forward);
                    let dw = cos * cos * cos * pixel_area / (n * n) as f32;
                    sum += (c.importance(w, h, r.d) * cos * dw) as f64;
                    // and the raster position of the ray is where it was made
                    let (rx, ry) = c.raster_of_direction(w, h, r.d).unwrap();
                    assert!(
                        (rx - px).abs() < 1e-3 && (ry - py).abs() < 1e-3,
                        "{px} {py}: {rx} {ry}"
                    );
                }
            }
            assert!((sum - 1.0).abs() < 1e-3, "{window:?}: {sum}");
            // pdf_we is importance's density over directions for a pinhole
            let d = c.ray(w, h, 10.0, 7.0).d;
            let (pp, pd) = c.pdf_we(w, h, d);
            let cos = d.dot(c.forward);
            assert!(pp == 1.0 && (pd - c.importance(w, h, d) * cos).abs() < 1e-4 * pd);
        }
        // behind the camera or outside the image: nothing
        let c = cam();
        assert_eq!(c.raster_of_direction(80, 50, Vec3::Z), None);
        assert_eq!(
            c.importance(80, 50, Vec3::new(5.0, 0.0, -1.0).normalize()),
            0.0
        );
    }

    #[test]
    fn a_point_sees_the_lens_and_reaches_its_pixel() {
        let mut c = cam();
        let (w, h) = (80, 50);
        // a point on the ray through pixel (20.5, 30.5) reaches that pixel
        let r = c.ray(w, h, 20.5, 30.5);
        let p = r.at(3.0);
        let s = c.sample_importance(w, h, p, (0.3, 0.7)).unwrap();
        assert!((s.raster.0 - 20.5).abs() < 1e-3 && (s.raster.1 - 30.5).abs() < 1e-3);
        assert!((s.dist - 3.0).abs() < 1e-4 && (s.wi + r.d).length() < 1e-5);
        // a thin lens: a point on the focus plane reaches the same pixel from every lens point
        c.lens_radius = 0.2;
        c.focus_distance = 4.0;
        let p = r.at(4.0 / r.d.dot(c.forward));
        for u in [(0.1, 0.2), (0.9, 0.5), (0.5, 0.99)] {
            let s = c.sample_importance(w, h, p, u).unwrap();
            assert!(
                (s.raster.0 - 20.5).abs() < 1e-2 && (s.raster.1 - 30.5).abs() < 1e-2,
                "{s:?}"
            );
            assert!((s.lens_point - c.position).length() <= 0.2 + 1e-6);
        }
        // an orthographic camera takes no light paths
        c.projection = Projection::Orthographic { half_width: 1.0 };
        assert!(c.sample_importance(w, h, p, (0.5, 0.5)).is_none());
    }

    fn cam() -> Camera {
        Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0), Vec3::Y, 90.0).unwrap()
    }

    /// The field of view's tangent is kept from construction: a camera whose `fov_degrees` is
    /// changed afterwards, by the field or by `set_fov_degrees`, makes the rays of a camera
    /// built with that field of view.
    #[test]
    fn a_changed_field_of_view_is_the_one_rays_see() {
        let built = Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0), Vec3::Y, 30.0).unwrap();
        let mut by_field = cam();
        by_field.fov_degrees = 30.0;
        let mut by_setter = cam();
        by_setter.set_fov_degrees(30.0);
        assert_eq!(by_setter, built);
        for (x, y) in [(0.0, 0.0), (3.5, 7.25), (64.0, 48.0)] {
            let want = built.generate_ray(64, 48, x, y, (0.5, 0.5), 0.0);
            assert_eq!(by_field.generate_ray(64, 48, x, y, (0.5, 0.5), 0.0), want);
            assert_eq!(by_setter.generate_ray(64, 48, x, y, (0.5, 0.5), 0.0), want);
            assert_ne!(cam().generate_ray(64, 48, x, y, (0.5, 0.5), 0.0).d, want.d);
        }
    }

    #[test]
    fn centre_ray_looks_forward() {
        let r = cam().ray(100, 50, 50.0, 25.0);
        assert!((r.d - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6);
        assert_eq!(r.o, Vec3::ZERO);
    }

    #[test]
    fn corner_rays_span_the_field_of_view() {
        let c = cam();
        // fov 90: the left and right image edges are at 45 degrees
        let left = c.ray(100, 50, 0.0, 25.0);
        assert!((left.d.x.atan2(-left.d.z).to_degrees() + 45.0).abs() < 1e-4);
        let right = c.ray(100, 50, 100.0, 25.0);
        assert!((right.d.x.atan2(-right.d.z).to_degrees() - 45.0).abs() < 1e-4);
        // top edge: d_y = (h / w) f = 0.5
        let top = c.ray(100, 50, 50.0, 0.0);
        assert!((top.d.y / -top.d.z - 0.5).abs() < 1e-6);
        // top-left corner is up and to the left
        let tl = c.ray(100, 50, 0.0, 0.0);
        assert!(tl.d.x < 0.0 && tl.d.y > 0.0);
    }

    #[test]
    fn camera_frame_is_right_handed_and_orthonormal() {
        let c = Camera::look_at(Vec3::new(1.0, 2.0, 3.0), Vec3::ZERO, Vec3::Y, 40.0).unwrap();
        assert!(c.right.dot(c.up).abs() < 1e-6 && c.forward.dot(c.up).abs() < 1e-6);
        assert!((c.right.cross(c.up) + c.forward).length() < 1e-5);
    }

    #[test]
    fn screen_window_shifts_the_image() {
        let mut c = cam();
        c.screen_window = Some([-1.0, 1.0, -0.5, 0.5]);
        let r = c.ray(100, 50, 50.0, 25.0);
        assert!(
            (r.d - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-6,
            "default window equals lecture"
        );
        // a window shifted by half a pixel puts pixel corners where centres were
        c.screen_window = Some([-1.0 - 0.01, 1.0 - 0.01, -0.5, 0.5]);
        let shifted = c.ray(100, 50, 50.5, 25.0);
        let plain = cam().ray(100, 50, 50.0, 25.0);
        assert!((shifted.d - plain.d).length() < 1e-6);
    }

    #[test]
    fn orthographic_rays_are_parallel_and_span_the_width() {
        let mut c = cam();
        c.projection = Projection::Orthographic { half_width: 3.0 };
        let (w, h) = (100, 50);
        for (x, y) in [(0.0, 0.0), (50.0, 25.0), (100.0, 50.0), (12.5, 40.0)] {
            let r = c.ray(w, h, x, y);
            assert_eq!(r.d, c.forward);
            // the origin on the plane through the eye: x from -3 to 3, y from 1.5 to -1.5
            let want = Vec3::new(-3.0 + 6.0 * x / 100.0, 1.5 - 3.0 * y / 50.0, 0.0);
            assert!((r.o - want).length() < 1e-5, "{:?} vs {want:?}", r.o);
        }
        // a screen window is in units of the half-width
        c.screen_window = Some([0.0, 1.0, 0.0, 1.0]);
        let r = c.ray(w, h, 100.0, 0.0);
        assert!(
            (r.o - Vec3::new(3.0, 3.0, 0.0)).length() < 1e-5,
            "{:?}",
            r.o
        );
        // the thin lens focuses parallel rays on the focus plane too
        c.lens_radius = 0.5;
        c.focus_distance = 4.0;
        let a = c.generate_ray(w, h, 30.0, 20.0, (0.1, 0.9), 0.0);
        let b = c.generate_ray(w, h, 30.0, 20.0, (0.8, 0.3), 0.0);
        let at = |r: &Ray| r.at(4.0 / r.d.dot(c.forward));
        assert!((at(&a) - at(&b)).length() < 1e-4 && (a.o - b.o).length() > 0.1);
    }

    #[test]
    fn thin_lens_focus_plane_is_sharp_and_off_it_blurs_by_the_circle_of_confusion() {
        let mut c = cam();
        c.lens_radius = 0.1;
        c.focus_distance = 5.0;
        let (w, h) = (100, 50);
        let (x, y) = (70.5, 20.5);
        let at = |r: &Ray, z: f32| r.at(z / r.d.dot(c.forward));
        let centre = c.generate_ray(w, h, x, y, (0.5, 0.5), 0.0);
        let (mut spread_focus, mut spread_near) = (0.0f32, 0.0f32);
        for i in 0..16 {
            for j in 0..16 {
                let r = c.generate_ray(
                    w,
                    h,
                    x,
                    y,
                    ((i as f32 + 0.5) / 16.0, (j as f32 + 0.5) / 16.0),
                    0.0,
                );
                spread_focus = spread_focus.max((at(&r, 5.0) - at(&centre, 5.0)).length());
                spread_near = spread_near.max((at(&r, 2.5) - at(&centre, 2.5)).length());
            }
        }
        assert!(
            spread_focus < 1e-5,
            "sharp on the focus plane: {spread_focus}"
        );
        // circle of confusion at z = 2.5: radius lens_radius * |z - f| / f = 0.05
        let predicted = 0.1 * (2.5f32 - 5.0).abs() / 5.0;
        assert!(
            (spread_near - predicted).abs() < 0.004,
            "{spread_near} vs {predicted}"
        );
    }

    #[test]
    fn moving_camera_interpolates_over_the_shutter() {
        let mut c = cam()
            .moving_to(Vec3::new(2.0, 0.0, 0.0), Vec3::new(2.0, 0.0, -1.0), Vec3::Y)
            .unwrap();
        c.shutter = [0.0, 1.0];
        let r = c.generate_ray(10, 10, 5.0, 5.0, (0.5, 0.5), 0.25);
        assert!((r.o - Vec3::new(0.5, 0.0, 0.0)).length() < 1e-6 && (r.time - 0.25).abs() < 1e-6);
    }

    #[test]
    fn rejects_degenerate_cameras() {
        assert_eq!(
            Camera::look_at(Vec3::ONE, Vec3::ONE, Vec3::Y, 45.0),
            Err(CameraError::LookAtIsPosition)
        );
        assert_eq!(
            Camera::look_at(Vec3::ZERO, Vec3::Y, Vec3::Y, 45.0),
            Err(CameraError::UpParallelToView)
        );
        assert_eq!(
            Camera::look_at(Vec3::ZERO, Vec3::Z, Vec3::Y, 180.0),
            Err(CameraError::BadFov)
        );
    }

    #[test]
    fn clipped_rays_run_from_the_near_plane_to_the_far_one() {
        // a tilted camera, so that depth along the view is not a coordinate
        let base = Camera::look_at(
            Vec3::new(1.0, 2.0, 3.0),
            Vec3::new(-2.0, 0.5, -4.0),
            Vec3::Y,
            70.0,
        )
        .unwrap();
        let depth = |c: &Camera, p: Vec3| (p - c.position).dot(c.forward);
        for kind in 0..3 {
            let mut c = base.clone();
            c.clip = [1.5, 6.0];
            match kind {
                1 => (c.lens_radius, c.focus_distance) = (0.3, 4.0),
                2 => c.projection = Projection::Orthographic { half_width: 2.0 },
                _ => {}
            }
            for (x, y) in [(0.5, 0.5), (31.0, 3.0), (16.0, 12.0)] {
                let r = c.generate_ray(32, 24, x, y, (0.8, 0.3), 0.0);
                let near = depth(&c, r.o);
                let far = depth(&c, r.at(r.t_max));
                assert!(
                    (near - 1.5).abs() < 1e-4 && (far - 6.0).abs() < 1e-4,
                    "{kind}: {near} {far}"
                );
                // the ray's start on the plane through the eye, on the same line
                let o = c.ray_start(&r);
                assert!(depth(&c, o).abs() < 1e-4, "{kind}: {}", depth(&c, o));
                assert!((r.o - o).cross(r.d).length() < 1e-4);
                // without clipping planes: the same line, from that start, for ever
                let mut open = c.clone();
                open.clip = [0.0, f32::INFINITY];
                let u = open.generate_ray(32, 24, x, y, (0.8, 0.3), 0.0);
                assert!((u.o - o).length() < 1e-4 && (u.d - r.d).length() < 1e-6);
                assert_eq!(u.t_max, f32::INFINITY);
                assert_eq!(open.ray_start(&u), u.o);
            }
        }
        // light joined to the camera only from between the planes, and clear only to the near one
        let mut c = base.clone();
        c.clip = [1.5, 6.0];
        for (z, seen) in [(1.0, false), (2.0, true), (5.9, true), (6.5, false)] {
            let p = c.position + c.forward * z + c.right * 0.1;
            let got = c.sample_importance(32, 24, p, (0.5, 0.5));
            assert_eq!(got.is_some(), seen, "depth {z}");
            if let Some(cs) = got {
                assert!((depth(&c, cs.near_point) - 1.5).abs() < 1e-4);
                assert!((cs.near_point - c.position).cross(p - c.position).length() < 1e-4);
            }
        }
    }
}
