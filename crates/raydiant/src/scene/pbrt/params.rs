//! A directive's parameter list: `"type name" value` pairs, typed, read by the importer one by
//! one. Every parameter must be read (pbrt-v4's rule): one that nothing read is an error, naming
//! it and its place.

use crate::error::{Error, Location};
use std::cell::Cell;

/// A parameter's values.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Numbers (`float`, `integer`, `point3`, `rgb`, a spectrum's pairs ...).
    Nums(Vec<f64>),
    /// Strings (`string`, `texture`, a named spectrum ...).
    Strs(Vec<String>),
    /// `bool`.
    Bools(Vec<bool>),
}

/// One `"type name" value` pair.
#[derive(Debug)]
pub struct Param {
    /// Its type as written (`float`, `rgb`, `point3` ...).
    pub ty: String,
    /// Its name.
    pub name: String,
    /// Its values.
    pub values: Values,
    /// Where the `"type name"` was written.
    pub at: Location,
    used: Cell<bool>,
}

impl Param {
    /// A parameter, not yet read.
    pub fn new(ty: String, name: String, values: Values, at: Location) -> Param {
        Param {
            ty,
            name,
            values,
            at,
            used: Cell::new(false),
        }
    }

    /// Marks it read (a parameter accepted and ignored).
    pub fn mark_read(&self) {
        self.used.set(true);
    }

    /// An error about this parameter, at its place.
    pub fn error(&self, message: impl std::fmt::Display) -> Error {
        self.at
            .error(format!("\"{} {}\": {message}", self.ty, self.name))
    }
}

/// A colour-like parameter as written.
#[derive(Clone, Debug, PartialEq)]
pub enum Spectral {
    /// `rgb`.
    Rgb([f32; 3]),
    /// `blackbody`: a temperature in kelvin.
    Blackbody(f32),
    /// `spectrum` by name (`"metal-Cu-eta"`).
    Named(String),
    /// A light's colour by its CIE 1931 chromaticity `(x, y)` (a named illuminant).
    Xy(f32, f32),
    /// `spectrum` as wavelength (nm) and value pairs.
    Samples(Vec<(f32, f32)>),
    /// `float` given where a spectrum may be: the same value at every wavelength.
    Constant(f32),
    /// `texture`: the name of a texture.
    Texture(String),
}

/// The parameters of one directive.
#[derive(Debug, Default)]
pub struct Params {
    list: Vec<Param>,
}

impl Params {
    /// The list, as parsed.
    pub fn new(list: Vec<Param>) -> Params {
        Params { list }
    }

    /// The parameters, given up (to keep as an `Attribute`'s defaults).
    pub fn into_list(self) -> Vec<Param> {
        self.list
    }

    /// Adds the parameters of `defaults` that this list does not give (an `Attribute`
    /// directive's).
    pub fn with_defaults(mut self, defaults: &[Param]) -> Params {
        for d in defaults {
            if !self.list.iter().any(|p| p.name == d.name) {
                self.list.push(Param::new(
                    d.ty.clone(),
                    d.name.clone(),
                    d.values.clone(),
                    d.at.clone(),
                ));
            }
        }
        self
    }

    /// The parameter `name`, marked read, if given; it must be of one of `types`.
    pub fn get(&self, name: &str, types: &[&str]) -> Result<Option<&Param>, Error> {
        let Some(p) = self.list.iter().find(|p| p.name == name) else {
            return Ok(None);
        };
        p.used.set(true);
        if !types.contains(&p.ty.as_str()) {
            return Err(p.error(format!("\"{name}\" must be of type {}", types.join(" or "))));
        }
        Ok(Some(p))
    }

    /// Whether `name` is given (without reading it).
    pub fn has(&self, name: &str) -> bool {
        self.list.iter().any(|p| p.name == name)
    }

    /// Marks `name` read: a parameter the importer accepts and ignores (it changes nothing
    /// raydiant draws).
    pub fn ignore(&self, name: &str) {
        if let Some(p) = self.list.iter().find(|p| p.name == name) {
            p.used.set(true);
        }
    }

    /// Marks every parameter read (for a directive that turns out to draw nothing).
    pub fn mark_all_read(&self) {
        self.list.iter().for_each(Param::mark_read);
    }

    fn nums<'a>(&self, p: &'a Param) -> Result<&'a [f64], Error> {
        match &p.values {
            Values::Nums(v) => Ok(v),
            _ => Err(p.error("expects numbers")),
        }
    }

    /// All the numbers of a parameter of one of `types`, their count a multiple of `k`.
    pub fn numbers(&self, name: &str, types: &[&str], k: usize) -> Result<Option<Vec<f64>>, Error> {
        let Some(p) = self.get(name, types)? else {
            return Ok(None);
        };
        let v = self.nums(p)?;
        if v.len() % k != 0 || v.is_empty() {
            return Err(p.error(format!(
                "expects a multiple of {k} numbers, found {}",
                v.len()
            )));
        }
        Ok(Some(v.to_vec()))
    }

    /// One number of a parameter of one of `types`.
    fn one(&self, name: &str, types: &[&str]) -> Result<Option<f64>, Error> {
        let Some(p) = self.get(name, types)? else {
            return Ok(None);
        };
        match self.nums(p)? {
            [x] => Ok(Some(*x)),
            v => Err(p.error(format!("expects one value, found {}", v.len()))),
        }
    }

    /// A `float`, or `default`.
    pub fn float(&self, name: &str, default: f32) -> Result<f32, Error> {
        Ok(self.one(name, &["float"])?.map_or(default, |x| x as f32))
    }

    /// `float` values.
    pub fn floats(&self, name: &str) -> Result<Option<Vec<f32>>, Error> {
        Ok(self
            .numbers(name, &["float"], 1)?
            .map(|v| v.into_iter().map(|x| x as f32).collect()))
    }

    /// An `integer`, or `default`.
    pub fn int(&self, name: &str, default: i64) -> Result<i64, Error> {
        let Some(p) = self.get(name, &["integer"])? else {
            return Ok(default);
        };
        match self.nums(p)? {
            [x] if x.fract() == 0.0 && x.abs() < 9.0e15 => Ok(*x as i64),
            [x] => Err(p.error(format!("expects an integer, found {x}"))),
            v => Err(p.error(format!("expects one value, found {}", v.len()))),
        }
    }

    /// `integer` values.
    pub fn ints(&self, name: &str) -> Result<Option<Vec<i64>>, Error> {
        let Some(v) = self.numbers(name, &["integer"], 1)? else {
            return Ok(None);
        };
        if let Some(x) = v.iter().find(|x| x.fract() != 0.0 || x.abs() >= 9.0e15) {
            let p = self.get(name, &["integer"])?.expect("given");
            return Err(p.error(format!("expects integers, found {x}")));
        }
        Ok(Some(v.into_iter().map(|x| x as i64).collect()))
    }

    /// Triples of a parameter of one of `types` (`point3`, `normal`, `vector3` ...).
    pub fn triples(&self, name: &str, types: &[&str]) -> Result<Option<Vec<[f32; 3]>>, Error> {
        Ok(self.numbers(name, types, 3)?.map(|v| {
            v.chunks(3)
                .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32])
                .collect()
        }))
    }

    /// Pairs of a `point2` (or `float`, as pbrt-v3 wrote uv) parameter.
    pub fn pairs(&self, name: &str) -> Result<Option<Vec<[f32; 2]>>, Error> {
        Ok(self
            .numbers(name, &["point2", "float"], 2)?
            .map(|v| v.chunks(2).map(|c| [c[0] as f32, c[1] as f32]).collect()))
    }

    /// One point (`point3`/`point`), or `default`.
    pub fn point(&self, name: &str, default: [f32; 3]) -> Result<[f32; 3], Error> {
        match self.triples(name, &["point3", "point"])? {
            None => Ok(default),
            Some(v) if v.len() == 1 => Ok(v[0]),
            Some(v) => {
                let p = self.get(name, &["point3", "point"])?.expect("given");
                Err(p.error(format!("expects one point, found {}", v.len())))
            }
        }
    }

    /// A `bool`, or `default`.
    pub fn bool(&self, name: &str, default: bool) -> Result<bool, Error> {
        let Some(p) = self.get(name, &["bool"])? else {
            return Ok(default);
        };
        match &p.values {
            Values::Bools(b) if b.len() == 1 => Ok(b[0]),
            _ => Err(p.error("expects one of true, false")),
        }
    }

    /// The strings of a parameter of one of `types`.
    pub fn strings_of(&self, name: &str, types: &[&str]) -> Result<Option<Vec<String>>, Error> {
        let Some(p) = self.get(name, types)? else {
            return Ok(None);
        };
        match &p.values {
            Values::Strs(s) if !s.is_empty() => Ok(Some(s.clone())),
            _ => Err(p.error("expects quoted strings")),
        }
    }

    /// A `string`, if given.
    pub fn string(&self, name: &str) -> Result<Option<String>, Error> {
        match self.strings_of(name, &["string"])? {
            None => Ok(None),
            Some(s) if s.len() == 1 => Ok(Some(s[0].clone())),
            Some(s) => {
                let p = self.get(name, &["string"])?.expect("given");
                Err(p.error(format!("expects one string, found {}", s.len())))
            }
        }
    }

    /// The place of a parameter, if given (for messages about its value).
    pub fn at(&self, name: &str) -> Option<Location> {
        self.list
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.at.clone())
    }

    /// A colour-like parameter (`rgb`, `blackbody`, `spectrum`, `texture`; `float` where
    /// `float_ok`).
    pub fn spectral(&self, name: &str, float_ok: bool) -> Result<Option<Spectral>, Error> {
        let types: &[&str] = if float_ok {
            &["rgb", "blackbody", "spectrum", "texture", "float", "color"]
        } else {
            &["rgb", "blackbody", "spectrum", "texture", "color"]
        };
        let Some(p) = self.get(name, types)? else {
            return Ok(None);
        };
        let n = |k: usize| -> Result<Vec<f32>, Error> {
            let v = self.nums(p)?;
            if v.len() != k {
                return Err(p.error(format!("expects {k} values, found {}", v.len())));
            }
            Ok(v.iter().map(|x| *x as f32).collect())
        };
        let s = match p.ty.as_str() {
            "rgb" | "color" => {
                let v = n(3)?;
                Spectral::Rgb([v[0], v[1], v[2]])
            }
            "blackbody" => Spectral::Blackbody(n(1)?[0]),
            "float" => Spectral::Constant(n(1)?[0]),
            "texture" => match &p.values {
                Values::Strs(s) if s.len() == 1 => Spectral::Texture(s[0].clone()),
                _ => return Err(p.error("expects one texture name")),
            },
            _ => match &p.values {
                Values::Strs(s) if s.len() == 1 => Spectral::Named(s[0].clone()),
                Values::Nums(v) if v.len() >= 2 && v.len() % 2 == 0 => {
                    Spectral::Samples(v.chunks(2).map(|c| (c[0] as f32, c[1] as f32)).collect())
                }
                _ => return Err(p.error("expects a named spectrum or wavelength and value pairs")),
            },
        };
        Ok(Some(s))
    }

    /// The first parameter that nothing read, as an error naming `what` it was given to.
    pub fn check_used(&self, what: &str) -> Result<(), Error> {
        match self.list.iter().find(|p| !p.used.get()) {
            None => Ok(()),
            Some(p) => Err(p.at.error(format!(
                "{what}: parameter \"{} {}\" is not read (unknown, or not for this type)",
                p.ty, p.name
            ))),
        }
    }
}
