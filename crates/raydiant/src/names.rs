//! The names of the renderer's choices (integrator, sampler, filter mode, tone mapper, falloff,
//! total internal reflection), written once beside each enum: the scene file reads them through
//! serde, the command line lists and parses them, and messages quote them, from the one list.

/// A choice that has a name: what the command line needs to list and parse it.
pub trait Named: std::str::FromStr<Err = String> + Copy + Send + Sync + 'static {
    /// Every choice's name, in the order the enum declares them.
    const NAMES: &'static [&'static str];
    /// This choice's name.
    fn name(self) -> &'static str;
}

/// Gives a fieldless enum its names: `NAMES` (in the order given), [`name`](#method.name),
/// `Display`, `FromStr` (an unknown name is an error that lists the known ones) and serde's
/// `Deserialize` from the name (an unknown name is serde's unknown-variant error).
macro_rules! named {
    ($t:ident, $what:literal { $($v:ident = $s:literal),+ $(,)? }) => {
        impl $t {
            #[doc = concat!("Every ", $what, "'s name, as a scene file and the command line spell it.")]
            pub const NAMES: &'static [&'static str] = &[$($s),+];

            #[doc = concat!("This ", $what, "'s name.")]
            pub fn name(self) -> &'static str {
                match self {
                    $($t::$v => $s),+
                }
            }
        }

        impl $crate::names::Named for $t {
            const NAMES: &'static [&'static str] = $t::NAMES;
            fn name(self) -> &'static str {
                $t::name(self)
            }
        }

        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $t {
            type Err = String;
            fn from_str(s: &str) -> Result<$t, String> {
                match s {
                    $($s => Ok($t::$v),)+
                    _ => Err(format!(
                        concat!("unknown ", $what, " {:?}: expected one of {}"),
                        s,
                        $t::NAMES.join(", ")
                    )),
                }
            }
        }

        impl<'de> serde::Deserialize<'de> for $t {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<$t, D::Error> {
                let s = String::deserialize(d)?;
                s.parse()
                    .map_err(|_| serde::de::Error::unknown_variant(&s, $t::NAMES))
            }
        }
    };
}

pub(crate) use named;

#[cfg(test)]
mod tests {
    use super::Named;
    use crate::film::FilterMode;
    use crate::image_io::Tonemap;
    use crate::light::Falloff;
    use crate::material::TotalInternalReflection;
    use crate::sampler::SamplerKind;
    use crate::scene::IntegratorKind;

    /// Every name parses to a choice that has that name, from a string and from TOML, and an
    /// unknown name is an error that lists them all.
    fn round_trip<T: Named + PartialEq + std::fmt::Debug + for<'de> serde::Deserialize<'de>>() {
        #[derive(serde::Deserialize)]
        struct Doc<T> {
            v: T,
        }
        assert!(!T::NAMES.is_empty());
        for &n in T::NAMES {
            let t: T = n.parse().unwrap();
            assert_eq!(t.name(), n);
            let doc: Doc<T> = toml::from_str(&format!("v = {n:?}")).unwrap();
            assert_eq!(doc.v, t);
        }
        let e = "no-such-name".parse::<T>().unwrap_err();
        assert!(T::NAMES.iter().all(|n| e.contains(n)), "{e}");
        let e = toml::from_str::<Doc<T>>("v = \"no-such-name\"")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("no-such-name") && e.contains(T::NAMES[0]), "{e}");
    }

    #[test]
    fn every_named_choice_round_trips() {
        round_trip::<IntegratorKind>();
        round_trip::<SamplerKind>();
        round_trip::<FilterMode>();
        round_trip::<Tonemap>();
        round_trip::<Falloff>();
        round_trip::<TotalInternalReflection>();
        assert_eq!(
            IntegratorKind::NAMES,
            ["whitted", "path", "light", "sppm", "photon", "bdpt", "vcm"]
        );
        assert_eq!(Falloff::InverseSquare.to_string(), "inverse_square");
    }
}
