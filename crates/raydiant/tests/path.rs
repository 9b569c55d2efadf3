//! The path tracer against known answers: a diffuse sphere inside a uniform emitter, the white
//! furnace, the BSDF's sampling against its pdf (a chi-square test), and the Cornell box against a
//! reference render.

mod common;

use raydiant::material::microfacet::{Distribution, Microfacet};
use raydiant::material::{Bsdf, Material, Metal, Model, ShadingPoint};
use raydiant::math::{Color, Vec3};
use raydiant::scene::{Background, IntegratorKind};
use raydiant::shape::{Shape, Sphere};
use raydiant::texture::Texture;
use raydiant::{Camera, RenderOptions, Scene};

/// A camera inside a big sphere looking at a small diffuse sphere of albedo `rho`.
fn sphere_in_emitter(rho: f32, enclosure: bool, integrator: IntegratorKind) -> Scene {
    let cam = Camera::look_at(Vec3::new(0.0, 0.0, -3.0), Vec3::ZERO, Vec3::Y, 20.0).unwrap();
    let mut s = common::builder(cam);
    let grey = common::material(
        &mut s,
        Material {
            color: Texture::Constant(Color::splat(rho)),
            ambient: 0.0,
            ..Material::default()
        },
    );
    common::add(&mut s, Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0)), grey);
    if enclosure {
        // a black emitter of radiance 1 all around, seen from inside (a glowing surface that is
        // not an area light emits on both sides)
        let lamp = common::material(
            &mut s,
            Material {
                color: Texture::Constant(Color::ZERO),
                diffuse: 0.0,
                ambient: 0.0,
                emission: Color::ONE,
                ..Material::default()
            },
        );
        common::add(&mut s, Shape::Sphere(Sphere::new(Vec3::ZERO, 10.0)), lamp);
    } else {
        s.background = Background::Color(Color::ONE);
    }
    s.settings.width = 16;
    s.settings.height = 16;
    s.settings.spp = 64;
    s.settings.max_depth = 64;
    s.settings.integrator = integrator;
    s.build().unwrap()
}

fn centre_mean(s: &Scene) -> f32 {
    let img = raydiant::render(s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    // the sphere fills the middle of the view
    let mut sum = 0.0;
    let mut n = 0;
    for y in 5..11 {
        for x in 5..11 {
            sum += img.get(x, y)[1];
            n += 1;
        }
    }
    sum / n as f32
}

#[test]
fn diffuse_sphere_inside_a_uniform_emitter_reflects_rho_times_its_radiance() {
    // The sphere sees the enclosure in every direction: incident radiance 1, so it leaves rho.
    for rho in [0.2f32, 0.5, 0.8] {
        let got = centre_mean(&sphere_in_emitter(rho, true, IntegratorKind::Path));
        assert!(
            (got - rho).abs() < 0.02 * rho.max(0.2),
            "path, rho {rho}: {got}"
        );
    }
}

#[test]
fn white_furnace() {
    // A sphere that reflects everything, in a uniform environment, disappears: it is the
    // environment's radiance wherever one looks.
    let got = centre_mean(&sphere_in_emitter(1.0, false, IntegratorKind::Path));
    assert!((got - 1.0).abs() < 0.01, "{got}");
}

#[test]
fn whitted_sees_the_emitter_as_ambient_free_black_without_lights() {
    // The Whitted integrator only counts lights it samples: with no light and no ambient, the
    // sphere is black however bright the enclosure (a known answer, and the reason for the path
    // tracer).
    let got = centre_mean(&sphere_in_emitter(0.5, true, IntegratorKind::Whitted));
    assert_eq!(got, 0.0);
}

/// Chi-square goodness of fit of a BSDF's sampled directions against its pdf
/// ([`common::chi_square_directions`]); the delta lobes' directions are left out.
fn chi_square(bsdf: &Bsdf, n: Vec3, wo: Vec3) -> (f64, usize) {
    common::chi_square_directions(
        n,
        200_000,
        |k| {
            let u = |d| raydiant::sampler::uniform(3, k, 0, 0, d);
            bsdf.sample(wo, u(0), (u(1), u(2)))
                .filter(|s| !s.delta)
                .map(|s| s.wi)
        },
        |w| bsdf.pdf(wo, w),
    )
}

/// A BSDF under test: a list of materials (a blend or two-sided one refers to the others), the
/// one to test (the last), and the side the ray arrives on.
struct Case {
    name: &'static str,
    materials: Vec<Material>,
    front_face: bool,
    /// The shading normal before a normal map bent it, for a clipped BSDF.
    unbent: Option<Vec3>,
}

impl Case {
    fn bsdf(&self, n: Vec3) -> Bsdf {
        let sp = ShadingPoint {
            n,
            tex: raydiant::texture::TexCoord::at(raydiant::math::Vec2::ZERO),
            dpdu: raydiant::math::orthonormal_basis(n).0,
            front_face: self.front_face,
            unbent: self.unbent,
        };
        Bsdf::new(&self.materials, self.materials.len() as u32 - 1, &sp)
    }
}

fn lobes() -> Vec<Case> {
    let base = Material {
        color: Texture::Constant(Color::splat(0.6)),
        ..Material::default()
    };
    let rough = |r: f32| Texture::Constant(Color::splat(r));
    let gold = Material {
        model: Model::Conductor(Metal::preset("gold").unwrap()),
        roughness: rough(0.3),
        ..base.clone()
    };
    let diffuse = Material {
        model: Model::Diffuse,
        ..base.clone()
    };
    // the principled weights in PRINCIPLED_WEIGHTS' order
    let principled = |c: Color, r: f32, eta: f32, w: [f32; 9]| Material {
        model: Model::Principled(Box::new(w.map(|x| Texture::Constant(Color::splat(x))))),
        color: Texture::Constant(c),
        ior: eta,
        roughness: rough(r),
        ..base.clone()
    };
    let glass = |r: f32| Material {
        model: Model::Dielectric,
        color: Texture::Constant(Color::ONE),
        ior: 1.5,
        roughness: rough(r),
        ..base.clone()
    };
    let plastic = |r: f32| Material {
        model: Model::Plastic {
            fdr_inside: raydiant::material::plastic::diffuse_fresnel(1.5),
            nonlinear: true,
            rough: None,
        },
        color: Texture::Constant(Color::new(0.2, 0.5, 0.8)),
        ior: 1.5,
        roughness: rough(r),
        ..base.clone()
    };
    let coated = |coat: f32, base_r: f32| Material {
        model: Model::CoatedConductor {
            metal: Metal::preset("gold").unwrap(),
            base_roughness: rough(base_r),
        },
        color: Texture::Constant(Color::ONE),
        ior: 1.5,
        roughness: rough(coat),
        ..base.clone()
    };
    let translucent = Material {
        model: Model::DiffuseTransmission {
            transmittance: Texture::Constant(Color::new(0.4, 0.3, 0.1)),
        },
        color: Texture::Constant(Color::new(0.3, 0.5, 0.2)),
        ..base.clone()
    };
    let one = |name, m: Material| Case {
        name,
        materials: vec![m],
        front_face: true,
        unbent: None,
    };
    vec![
        one("lambert (classic)", base.clone()),
        one(
            "lambert + phong",
            Material {
                diffuse: 0.5,
                specular: Color::splat(0.3),
                shininess: 20.0,
                ..base.clone()
            },
        ),
        one(
            "glossy mirror",
            Material {
                diffuse: 0.0,
                reflect: Color::splat(0.9),
                reflect_roughness: 0.3,
                ..base.clone()
            },
        ),
        one("diffuse", diffuse.clone()),
        one("rough gold (GGX)", gold.clone()),
        one(
            "brushed gold (anisotropic GGX)",
            Material {
                roughness_v: Some(rough(0.7)),
                roughness: rough(0.2),
                ..gold.clone()
            },
        ),
        one(
            "very rough aluminium (GGX)",
            Material {
                model: Model::Conductor(Metal::preset("aluminium").unwrap()),
                roughness: rough(0.7),
                ..base.clone()
            },
        ),
        one("rough glass, entering", glass(0.4)),
        Case {
            name: "very rough glass, leaving",
            materials: vec![glass(0.7)],
            front_face: false,
            unbent: None,
        },
        one("diffuse transmission", translucent.clone()),
        Case {
            name: "diffuse transmission, from the back",
            materials: vec![translucent],
            front_face: false,
            unbent: None,
        },
        one("smooth coat over rough gold", coated(0.0, 0.4)),
        one("rough coat over rough gold", coated(0.3, 0.5)),
        one("rough coat over a gold mirror", coated(0.4, 0.0)),
        one(
            "thin glass",
            Material {
                model: Model::ThinDielectric { eta: 1.5 },
                color: Texture::Constant(Color::ONE),
                ..base.clone()
            },
        ),
        one("smooth plastic", plastic(0.0)),
        one("rough plastic", plastic(0.4)),
        one(
            "rough Beckmann plastic, linear, with the rough coating's tables",
            Material {
                model: Model::Plastic {
                    fdr_inside: raydiant::material::plastic::diffuse_fresnel(1.5),
                    nonlinear: false,
                    rough: Some(std::sync::Arc::new(
                        raydiant::material::plastic::RoughCoating::new(
                            Microfacet::new(0.25).with_kind(Distribution::Beckmann),
                            1.5,
                        ),
                    )),
                },
                distribution: Distribution::Beckmann,
                ..plastic(0.5)
            },
        ),
        one(
            "rough gold (Beckmann)",
            Material {
                distribution: Distribution::Beckmann,
                ..gold.clone()
            },
        ),
        one(
            "brushed gold (anisotropic Beckmann)",
            Material {
                roughness_v: Some(rough(0.7)),
                roughness: rough(0.3),
                distribution: Distribution::Beckmann,
                ..gold.clone()
            },
        ),
        one(
            "rough glass, entering (Beckmann)",
            Material {
                distribution: Distribution::Beckmann,
                ..glass(0.4)
            },
        ),
        Case {
            name: "rough glass, leaving (Beckmann)",
            materials: vec![Material {
                distribution: Distribution::Beckmann,
                ..glass(0.6)
            }],
            front_face: false,
            unbent: None,
        },
        Case {
            name: "blend of diffuse and rough gold",
            materials: vec![
                diffuse.clone(),
                gold.clone(),
                Material {
                    model: Model::Blend {
                        a: 0,
                        b: 1,
                        weight: Texture::Constant(Color::splat(0.3)),
                    },
                    ..base.clone()
                },
            ],
            front_face: true,
            unbent: None,
        },
        Case {
            name: "principled: metal, tinted specular, sheen and a clear coat",
            materials: vec![principled(
                Color::new(0.2, 0.5, 0.9),
                0.3,
                1.6,
                [0.4, 0.0, 0.0, 0.6, 0.7, 0.5, 0.8, 0.3, 0.0],
            )],
            front_face: true,
            unbent: None,
        },
        Case {
            name: "principled glass, anisotropic, entering",
            materials: vec![principled(
                Color::new(0.9, 0.8, 0.6),
                0.45,
                1.45,
                [0.0, 0.7, 0.5, 0.0, 0.0, 0.0, 0.5, 0.9, 0.4],
            )],
            front_face: true,
            unbent: None,
        },
        Case {
            name: "principled glass, leaving",
            materials: vec![principled(
                Color::new(0.9, 0.8, 0.6),
                0.45,
                1.45,
                [0.0, 0.7, 0.0, 0.0, 0.0, 0.0, 0.5, 0.9, 0.0],
            )],
            front_face: false,
            unbent: None,
        },
        Case {
            name: "rough plastic around a bent normal, clipped by the unbent one",
            materials: vec![plastic(0.3)],
            front_face: true,
            unbent: Some(Vec3::new(0.5, 0.75f32.sqrt(), 0.0)),
        },
        Case {
            name: "two-sided, seen from the back (rough gold)",
            materials: vec![
                diffuse,
                gold,
                Material {
                    model: Model::TwoSided { front: 0, back: 1 },
                    ..base.clone()
                },
            ],
            front_face: false,
            unbent: None,
        },
    ]
}

#[test]
fn sampled_directions_follow_the_pdf() {
    let n = Vec3::Y;
    for case in lobes() {
        for wo in [
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.6, 0.8, 0.0),
            Vec3::new(-0.9, 0.3, 0.3).normalize(),
        ] {
            let bsdf = case.bsdf(n);
            let (chi2, dof) = chi_square(&bsdf, n, wo);
            // the 99.9% quantile of chi-square is below dof + 4.4 sqrt(2 dof) + 10 for these dofs
            let limit = dof as f64 + 4.4 * (2.0 * dof as f64).sqrt() + 10.0;
            assert!(
                chi2 < limit,
                "{}, wo {wo:?}: chi2 {chi2:.1} with {dof} dof (limit {limit:.1})",
                case.name
            );
        }
    }
}

#[test]
fn sample_reports_the_pdf_that_pdf_gives_and_conserves_energy() {
    let n = Vec3::Y;
    for case in lobes() {
        let name = case.name;
        let bsdf = case.bsdf(n);
        for wo in [
            Vec3::Y,
            Vec3::new(0.6, 0.8, 0.0),
            Vec3::new(0.0, 0.2, 0.98).normalize(),
        ] {
            let mut albedo = Color::ZERO;
            let k = 50_000u32;
            for i in 0..k {
                let u = |d| raydiant::sampler::uniform(5, i, 0, 0, d);
                if let Some(s) = bsdf.sample(wo, u(0), (u(1), u(2))) {
                    assert!(
                        s.weight.is_finite() && s.weight.min_element() >= 0.0,
                        "{name}"
                    );
                    if !s.delta {
                        let p = bsdf.pdf(wo, s.wi);
                        assert!(
                            (s.pdf - p).abs() <= 1e-3 * p.max(1e-3),
                            "{name}: {} vs {p}",
                            s.pdf
                        );
                    }
                    // energy, not radiance: undo the 1 / eta^2 of a refraction
                    albedo += s.weight * (s.eta * s.eta) / k as f32;
                    // reciprocity of the reflection (transmission's generalised form is tested
                    // in dielectric.rs); near the critical angle from inside glass the Fresnel
                    // term's slope is unbounded, and the rounding between o.h and i.h shows
                    // (a clipped BSDF's shadowing term dims the light's direction only: not
                    // reciprocal, as in Mitsuba)
                    if !s.delta && s.wi.dot(n) > 0.0 && case.unbent.is_none() {
                        let (f1, f2) = (bsdf.eval(wo, s.wi), bsdf.eval(s.wi, wo));
                        assert!(
                            (f1 - f2).abs().max_element() <= 1e-3 * f1.max_element().max(1.0),
                            "{name}: reciprocity {f1} {f2} {wo} {}",
                            s.wi
                        );
                    }
                }
            }
            // (Disney's principled model adds its sheen and coat to the base without taking
            // them from it, as Mitsuba's does: up to 5% more than arrives at grazing angles)
            let most = if name.starts_with("principled") {
                1.1
            } else {
                1.02
            };
            assert!(
                albedo.max_element() <= most,
                "{name}: albedo {albedo:?} at {wo:?}"
            );
        }
    }
}

#[test]
fn cornell_box_matches_the_reference() {
    // Bitterli's Cornell box at 32x32, against Tungsten's 1024x1024 reference render box-filtered
    // to 32x32 (committed as tests/data/cornell-32.exr). The mean of each channel within 2%, and
    // the RMSE (leaving out the light) below a bound that noise at 256 spp stays under. Checked by
    // breaking the renderer on purpose: counting emitters hit by BSDF rays at full weight (no MIS)
    // gives a red mean 59% high, a Lambertian lobe 20% too dark gives 20% low; both fail here.
    let mut s = common::scene_at("cornell-box.toml", 32, 32, 256);
    s.settings_mut().filter = raydiant::film::Filter::Box { radius: 0.5 }; // as the reference's box downsampling
    let img = raydiant::render(&s, &RenderOptions::default(), None)
        .unwrap()
        .image;
    let reference = common::cornell_reference();
    common::assert_means_within(&img, &reference, 0.02);
    let mut se = 0.0f64;
    let mut n = 0;
    for (p, q) in img.pixels.iter().zip(&reference.pixels) {
        if q.iter().all(|&v| v <= 2.0) {
            se += (0..3)
                .map(|k| (p[k] as f64 - q[k] as f64).powi(2))
                .sum::<f64>();
            n += 3;
        }
    }
    let rmse = (se / n as f64).sqrt();
    assert!(rmse < 0.02, "rmse {rmse}");
}

/// The path tracer's light from a sky, read each way (texel by texel, bilinear, bilinear with
/// the rows at the poles and turned), against quadrature of what that sky gives.
#[test]
fn environment_light_irradiance_matches_quadrature() {
    use raydiant::light::{EnvFilter, EnvOptions};
    for (filter, to_world) in [
        (EnvFilter::Nearest, None),
        (EnvFilter::Bilinear, None),
        (
            EnvFilter::BilinearPoles,
            Some(
                raydiant::math::Mat3A::from_rotation_x(0.4)
                    * raydiant::math::Mat3A::from_rotation_y(1.0),
            ),
        ),
    ] {
        environment_irradiance(EnvOptions {
            filter,
            to_world,
            ..EnvOptions::default()
        });
    }
}

fn environment_irradiance(options: raydiant::light::EnvOptions) {
    use raydiant::integrator::{Integrator, PathTracer, Stats};
    use raydiant::light::Environment;
    use raydiant::math::Ray;
    use raydiant::sampler::{SampleRef, SamplerKind};
    // a sky with a gradient and a small bright sun
    let (w, h) = (64u32, 32u32);
    let mut pixels = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let sun = (x == 40 || x == 41) && y == 6;
            let g = 0.2 + 0.6 * (1.0 - y as f32 / h as f32);
            pixels.push(if sun {
                [400.0, 300.0, 200.0]
            } else {
                [g * 0.5, g * 0.7, g]
            });
        }
    }
    let env = Environment::build(
        raydiant::Image {
            width: w,
            height: h,
            pixels,
        },
        &options,
    );
    // what a white Lambertian of albedo rho facing up reflects: rho / pi * int L cos over the hemisphere
    let rho = 0.5f32;
    let (nt, np) = (w as usize * 8, h as usize * 8);
    let mut want = 0.0f64;
    for i in 0..nt / 2 {
        let theta = (i as f32 + 0.5) / nt as f32 * std::f32::consts::PI;
        for j in 0..np * 2 {
            let phi = (j as f32 + 0.5) / (np * 2) as f32 * 2.0 * std::f32::consts::PI;
            let d = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            let dw = theta.sin()
                * (std::f32::consts::PI / nt as f32)
                * (2.0 * std::f32::consts::PI / (np * 2) as f32);
            want += (env.eval(d).y * theta.cos() * dw) as f64;
        }
    }
    let want = want as f32 * rho / std::f32::consts::PI;

    let cam = Camera::look_at(Vec3::new(0.0, 3.0, 0.01), Vec3::ZERO, Vec3::Y, 20.0).unwrap();
    let mut s = common::builder(cam);
    let m = common::material(
        &mut s,
        Material {
            color: Texture::Constant(Color::splat(rho)),
            ambient: 0.0,
            ..Material::default()
        },
    );
    common::add(&mut s, Shape::Sphere(Sphere::new(Vec3::ZERO, 1.0)), m);
    s.background = Background::Environment(std::sync::Arc::new(env));
    let s = s.build().unwrap();
    let path = PathTracer {
        max_depth: 2,
        hide_emitters: false,
    };
    let n = 8192;
    let ray = Ray::new(Vec3::new(0.0, 3.0, 0.0), -Vec3::Y);
    let mut sum = 0.0f32;
    for i in 0..n {
        let sample = SampleRef::new(SamplerKind::Sobol, 2, 0, 0, i, n);
        sum += path.li(&s, &ray, &sample, &mut Stats::default()).y;
    }
    // the camera ray's own view of the sky is not part of it: only the sphere's top is hit
    let got = sum / n as f32;
    assert!(
        (got - want).abs() < 0.02 * want,
        "{options:?}: {got} vs {want}"
    );
}

#[test]
fn splatting_the_filter_lowers_the_noise() {
    // The same tent filter, reconstructed two ways: splatting each sample over the pixels within
    // the radius gives each pixel 2.25 times the effective samples of importance sampling the
    // filter, so the difference between two independent renders (twice the variance) is at most
    // about 1/1.5 as large. Measured on the Cornell box at 32x32, 16 spp, independent samples, leaving
    // out the light (where the reference exceeds 2).
    use raydiant::film::FilterMode;
    let reference = common::cornell_reference();
    let mut s = common::scene_at("cornell-box.toml", 32, 32, 16);
    s.settings_mut().sampler = raydiant::sampler::SamplerKind::Independent;
    let noise = |mode: FilterMode| {
        let mut s = s.clone();
        s.settings_mut().filter_mode = mode;
        let a = raydiant::render(&s, &RenderOptions::default(), None).unwrap();
        s.settings_mut().seed = 1;
        let b = raydiant::render(&s, &RenderOptions::default(), None).unwrap();
        let (mut se, mut n) = (0.0f64, 0);
        for ((p, q), r) in a
            .image
            .pixels
            .iter()
            .zip(&b.image.pixels)
            .zip(&reference.pixels)
        {
            if r.iter().all(|&v| v <= 2.0) {
                se += (0..3)
                    .map(|k| (p[k] - q[k]) as f64)
                    .map(|d| d * d)
                    .sum::<f64>();
                n += 3;
            }
        }
        (se / n as f64).sqrt()
    };
    let (splat, importance) = (noise(FilterMode::Splat), noise(FilterMode::Importance));
    let r = splat / importance;
    // (measured: 0.33; the sharper samples of importance sampling also leave more fireflies)
    assert!(
        r > 0.2 && r < 0.8,
        "splat {splat} / importance {importance} = {r}"
    );
}

#[test]
fn white_plastic_and_clear_glass_lose_no_energy() {
    // Known answers: a white smooth plastic reflects everything (coating + base with its
    // inter-reflections), and so does smooth glass (reflected + transmitted energy, the 1 / eta^2
    // of radiance undone); rough glass loses only GGX's missing multiple scattering, a few percent.
    let albedo = |m: Material, front_face: bool, wo: Vec3| {
        let case = Case {
            name: "",
            materials: vec![m],
            front_face,
            unbent: None,
        };
        let bsdf = case.bsdf(Vec3::Z);
        let k = 100_000u32;
        let mut e = Color::ZERO;
        for i in 0..k {
            let u = |d| raydiant::sampler::uniform(9, i, 0, 0, d);
            if let Some(s) = bsdf.sample(wo, u(0), (u(1), u(2))) {
                e += s.weight * (s.eta * s.eta) / k as f32;
            }
        }
        e.x
    };
    let white = Texture::Constant(Color::ONE);
    let plastic = Material {
        model: Model::Plastic {
            fdr_inside: raydiant::material::plastic::diffuse_fresnel(1.5),
            nonlinear: true,
            rough: None,
        },
        color: white.clone(),
        ..Material::default()
    };
    let glass = |r: f32| Material {
        model: Model::Dielectric,
        color: white.clone(),
        roughness: Texture::Constant(Color::splat(r)),
        ..Material::default()
    };
    for wo in [
        Vec3::Z,
        Vec3::new(0.6, 0.0, 0.8),
        Vec3::new(0.0, 0.9, 0.3).normalize(),
    ] {
        let p = albedo(plastic.clone(), true, wo);
        assert!((p - 1.0).abs() < 0.015, "white plastic at {wo:?}: {p}");
        for front in [true, false] {
            let g = albedo(glass(0.0), front, wo);
            assert!((g - 1.0).abs() < 1e-3, "smooth glass at {wo:?}: {g}");
            let r = albedo(glass(0.3), front, wo);
            assert!(
                r > 0.93 && r <= 1.005,
                "rough glass at {wo:?} (front {front}): {r}"
            );
        }
    }
}

/// A diffuse quad of albedo 0.5 facing up, filling the view of a camera above it, under a sky
/// of radiance 1: a uniform colour (found by BSDF rays only), or the same as an environment map
/// (found by light sampling and BSDF rays, weighted by MIS), or a glowing enclosure that is no
/// area light.
fn quad_under_sky(sky: &str, max_depth: u32) -> Scene {
    use raydiant::shape::Quad;
    let cam = Camera::look_at(Vec3::new(0.0, 1.0, 0.0), Vec3::ZERO, Vec3::Z, 30.0).unwrap();
    let mut s = common::builder(cam);
    let grey = common::material(
        &mut s,
        Material {
            model: Model::Diffuse,
            color: Texture::Constant(Color::splat(0.5)),
            ..Material::default()
        },
    );
    let quad = Quad::new(
        Vec3::new(-50.0, 0.0, -50.0),
        Vec3::new(0.0, 0.0, 100.0),
        Vec3::new(100.0, 0.0, 0.0),
    );
    common::add(&mut s, Shape::Quad(quad), grey);
    match sky {
        "colour" => s.background = Background::Color(Color::ONE),
        "environment" => {
            let env = raydiant::light::Environment::new(
                raydiant::Image {
                    width: 8,
                    height: 4,
                    pixels: vec![[1.0; 3]; 32],
                },
                1.0,
                0.0,
            );
            s.background = Background::Environment(std::sync::Arc::new(env));
        }
        _ => {
            let glow = common::material(
                &mut s,
                Material {
                    model: Model::Diffuse,
                    color: Texture::Constant(Color::ZERO),
                    emission: Color::ONE,
                    ..Material::default()
                },
            );
            common::add(&mut s, Shape::Sphere(Sphere::new(Vec3::ZERO, 1000.0)), glow);
        }
    }
    s.settings.width = 8;
    s.settings.height = 8;
    s.settings.spp = 64;
    s.settings.max_depth = max_depth;
    s.settings.integrator = IntegratorKind::Path;
    s.build().unwrap()
}

#[test]
fn the_depth_limit_cuts_no_light_from_the_last_vertex() {
    // Every point of the quad sees the sky over its whole upper hemisphere: it reflects
    // 0.5 x 1 at any depth from 1 (direct lighting) on. Light sampling alone at the last vertex,
    // or a BSDF ray left untraced there, would lose part of it.
    for sky in ["colour", "environment", "enclosure"] {
        for depth in [1, 2, 3] {
            let img =
                raydiant::render(&quad_under_sky(sky, depth), &RenderOptions::default(), None)
                    .unwrap()
                    .image;
            let m = img.mean();
            for c in m {
                assert!(
                    (c - 0.5).abs() < 0.01,
                    "{sky} sky, max_depth {depth}: mean {m:?}"
                );
            }
        }
    }
}
