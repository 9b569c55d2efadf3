//! Expressions of `x`, `y`, `z` typed into a scene file (`f = "x^2 + y^2 + z^2 - 1"`), compiled
//! once to a postfix program and evaluated three ways by one interpreter: at a point (`f64`),
//! over a box (interval arithmetic: an enclosure of every value `f` takes there, which is how
//! the implicit surface's root finder knows a stretch of the ray holds no root), and with its
//! gradient (forward automatic differentiation: dual numbers carrying `df/dx, df/dy, df/dz`,
//! the surface's normal, exact rather than by finite differences).
//!
//! The language: numbers, `x`, `y`, `z`, the constants `pi` and `e`, named parameters, `+ - * /`,
//! `^` (right-associative, above unary minus: `-x^2` is `-(x^2)`), parentheses, and the
//! functions `sqrt abs sin cos tan exp log min max pow`.

use std::collections::BTreeMap;

/// A compiled expression.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    ops: Vec<Op>,
    /// The most values the program holds at once.
    depth: usize,
}

/// An error in an expression: the character (from 1) where it is, and what.
#[derive(Clone, Debug, PartialEq)]
pub struct ExprError {
    /// The column inside the expression, from 1.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Const(f64),
    X,
    Y,
    Z,
    Add,
    Sub,
    Mul,
    Div,
    Neg,
    /// `^` with an integer exponent (the common case, exact over intervals).
    PowI(i32),
    Pow,
    Fn1(F1),
    Min,
    Max,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum F1 {
    Sqrt,
    Abs,
    Sin,
    Cos,
    Tan,
    Exp,
    Log,
}

/// The syntax tree, before constant folding and emission.
#[derive(Clone)]
enum Node {
    Num(f64),
    Var(u8),
    Un(F1Or, Box<Node>),
    Bin(char, Box<Node>, Box<Node>, usize),
}

#[derive(Clone)]
enum F1Or {
    Neg,
    F(F1),
}

impl Expr {
    /// Parses `src` with `params` as named constants.
    pub fn parse(src: &str, params: &BTreeMap<String, f64>) -> Result<Expr, ExprError> {
        const TAKEN: [&str; 24] = [
            "x",
            "y",
            "z",
            "pi",
            "e",
            "sqrt",
            "abs",
            "sin",
            "cos",
            "tan",
            "exp",
            "log",
            "min",
            "max",
            "pow",
            "length",
            "clamp",
            "smin",
            "smax",
            "sdsphere",
            "sdbox",
            "sdtorus",
            "sdcylinder",
            "sdcapsule",
        ];
        if let Some(name) = params.keys().find(|k| TAKEN.contains(&k.as_str())) {
            return Err(ExprError {
                column: 1,
                message: format!(
                    "the parameter {name:?} has the name of a variable, constant or function"
                ),
            });
        }
        let chars: Vec<char> = src.chars().collect();
        if chars.len() > MAX_LENGTH {
            return Err(ExprError {
                column: MAX_LENGTH + 1,
                message: format!("longer than {MAX_LENGTH} characters"),
            });
        }
        let mut p = Parser {
            s: &chars,
            i: 0,
            params,
            depth: 0,
        };
        let tree = p.sum()?;
        p.space();
        if p.i < chars.len() {
            return Err(p.err(format!("unexpected {:?}", chars[p.i])));
        }
        let tree = fold(tree)?;
        let mut ops = Vec::new();
        emit(&tree, &mut ops);
        let (mut depth, mut max) = (0usize, 0usize);
        for op in &ops {
            match op {
                Op::Const(_) | Op::X | Op::Y | Op::Z => depth += 1,
                Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Pow | Op::Min | Op::Max => depth -= 1,
                _ => {}
            }
            max = max.max(depth);
        }
        Ok(Expr { ops, depth: max })
    }

    /// The value at `(x, y, z)`, in any arithmetic: `f64`, [`Interval`] or [`Dual`].
    pub fn eval<T: Num>(&self, x: T, y: T, z: T) -> T {
        // (the values on the stack, not the heap, for all but the deepest expressions)
        const SMALL: usize = 16;
        if self.depth <= SMALL {
            self.run(&mut [T::constant(0.0); SMALL], x, y, z)
        } else {
            self.run(&mut vec![T::constant(0.0); self.depth], x, y, z)
        }
    }

    fn run<T: Num>(&self, stack: &mut [T], x: T, y: T, z: T) -> T {
        let mut n = 0usize;
        for op in &self.ops {
            match *op {
                Op::Const(c) => {
                    stack[n] = T::constant(c);
                    n += 1;
                }
                Op::X | Op::Y | Op::Z => {
                    stack[n] = match op {
                        Op::X => x,
                        Op::Y => y,
                        _ => z,
                    };
                    n += 1;
                }
                Op::Neg => stack[n - 1] = stack[n - 1].neg(),
                Op::PowI(k) => stack[n - 1] = stack[n - 1].powi(k),
                Op::Fn1(f) => {
                    let a = stack[n - 1];
                    stack[n - 1] = match f {
                        F1::Sqrt => a.sqrt(),
                        F1::Abs => a.abs(),
                        F1::Sin => a.sin(),
                        F1::Cos => a.cos(),
                        F1::Tan => a.tan(),
                        F1::Exp => a.exp(),
                        F1::Log => a.ln(),
                    };
                }
                bin => {
                    let (a, b) = (stack[n - 2], stack[n - 1]);
                    n -= 1;
                    stack[n - 1] = match bin {
                        Op::Add => a.add(b),
                        Op::Sub => a.sub(b),
                        Op::Mul => a.mul(b),
                        Op::Div => a.div(b),
                        Op::Pow => a.powf(b),
                        Op::Min => a.min(b),
                        _ => a.max(b),
                    };
                }
            }
        }
        stack[0]
    }

    /// Whether the expression does not depend on `x`, `y` or `z`.
    pub fn is_constant(&self) -> bool {
        !self.ops.iter().any(|o| matches!(o, Op::X | Op::Y | Op::Z))
    }
}

/// The longest expression (its tree is walked recursively).
pub const MAX_LENGTH: usize = 4096;

/// The deepest nesting of parentheses, calls and signs.
pub const MAX_NESTING: u32 = 100;

struct Parser<'a> {
    s: &'a [char],
    i: usize,
    params: &'a BTreeMap<String, f64>,
    depth: u32,
}

impl Parser<'_> {
    fn err(&self, message: String) -> ExprError {
        ExprError {
            column: self.i + 1,
            message,
        }
    }

    fn space(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_whitespace() {
            self.i += 1;
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.space();
        self.s.get(self.i).copied()
    }

    fn sum(&mut self) -> Result<Node, ExprError> {
        self.nest()?;
        let mut a = self.product()?;
        while let Some(c @ ('+' | '-')) = self.peek() {
            let at = self.i;
            self.i += 1;
            a = Node::Bin(c, Box::new(a), Box::new(self.product()?), at);
        }
        self.depth -= 1;
        Ok(a)
    }

    fn nest(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(self.err(format!("nested more than {MAX_NESTING} deep")));
        }
        Ok(())
    }

    fn product(&mut self) -> Result<Node, ExprError> {
        let mut a = self.unary()?;
        while let Some(c @ ('*' | '/')) = self.peek() {
            let at = self.i;
            self.i += 1;
            a = Node::Bin(c, Box::new(a), Box::new(self.unary()?), at);
        }
        Ok(a)
    }

    fn unary(&mut self) -> Result<Node, ExprError> {
        self.nest()?;
        let n = match self.peek() {
            Some('-') => {
                self.i += 1;
                Node::Un(F1Or::Neg, Box::new(self.unary()?))
            }
            Some('+') => {
                self.i += 1;
                self.unary()?
            }
            _ => self.power()?,
        };
        self.depth -= 1;
        Ok(n)
    }

    fn power(&mut self) -> Result<Node, ExprError> {
        let base = self.atom()?;
        if self.peek() == Some('^') {
            let at = self.i;
            self.i += 1;
            let exp = self.unary()?;
            return Ok(Node::Bin('^', Box::new(base), Box::new(exp), at));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Node, ExprError> {
        let Some(c) = self.peek() else {
            return Err(self.err("the expression ends where a value should be".into()));
        };
        if c == '(' {
            self.i += 1;
            let e = self.sum()?;
            if self.peek() != Some(')') {
                return Err(self.err("expected ')'".into()));
            }
            self.i += 1;
            return Ok(e);
        }
        if c.is_ascii_digit() || c == '.' {
            let start = self.i;
            while self.i < self.s.len()
                && (self.s[self.i].is_ascii_digit() || self.s[self.i] == '.')
            {
                self.i += 1;
            }
            // an exponent: 1e-3
            if self.i < self.s.len() && matches!(self.s[self.i], 'e' | 'E') {
                let save = self.i;
                self.i += 1;
                if self.i < self.s.len() && matches!(self.s[self.i], '+' | '-') {
                    self.i += 1;
                }
                if self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                    while self.i < self.s.len() && self.s[self.i].is_ascii_digit() {
                        self.i += 1;
                    }
                } else {
                    self.i = save;
                }
            }
            let text: String = self.s[start..self.i].iter().collect();
            return text.parse::<f64>().map(Node::Num).map_err(|_| ExprError {
                column: start + 1,
                message: format!("{text:?} is not a number"),
            });
        }
        if c.is_alphabetic() || c == '_' {
            let start = self.i;
            while self.i < self.s.len()
                && (self.s[self.i].is_alphanumeric() || self.s[self.i] == '_')
            {
                self.i += 1;
            }
            let name: String = self.s[start..self.i].iter().collect();
            let at = ExprError {
                column: start + 1,
                message: String::new(),
            };
            if self.peek() == Some('(') {
                self.i += 1;
                let mut args = vec![self.sum()?];
                while self.peek() == Some(',') {
                    self.i += 1;
                    args.push(self.sum()?);
                }
                if self.peek() != Some(')') {
                    return Err(self.err("expected ',' or ')'".into()));
                }
                self.i += 1;
                if let Some(made) = derived(&name, &args, start) {
                    return made.map_err(|message| ExprError { message, ..at });
                }
                let want = match name.as_str() {
                    "min" | "max" | "pow" => 2,
                    _ => 1,
                };
                let f = match name.as_str() {
                    "sqrt" => Some(F1::Sqrt),
                    "abs" => Some(F1::Abs),
                    "sin" => Some(F1::Sin),
                    "cos" => Some(F1::Cos),
                    "tan" => Some(F1::Tan),
                    "exp" => Some(F1::Exp),
                    "log" => Some(F1::Log),
                    "min" | "max" | "pow" => None,
                    _ => {
                        return Err(ExprError {
                            message: format!("unknown function {name:?}: the functions are sqrt, abs, sin, cos, tan, exp, log, min, max, pow, length, clamp, smin, smax, sdsphere, sdbox, sdtorus, sdcylinder, sdcapsule"),
                            ..at
                        })
                    }
                };
                if args.len() != want {
                    return Err(ExprError {
                        message: format!("{name} takes {want} argument(s), not {}", args.len()),
                        ..at
                    });
                }
                let mut it = args.into_iter();
                let a = it.next().expect("an argument");
                return Ok(match f {
                    Some(f) => Node::Un(F1Or::F(f), Box::new(a)),
                    None => {
                        let b = it.next().expect("a second argument");
                        let op = match name.as_str() {
                            "min" => 'm',
                            "max" => 'M',
                            _ => '^',
                        };
                        Node::Bin(op, Box::new(a), Box::new(b), start)
                    }
                });
            }
            return Ok(match name.as_str() {
                "x" => Node::Var(0),
                "y" => Node::Var(1),
                "z" => Node::Var(2),
                "pi" => Node::Num(std::f64::consts::PI),
                "e" => Node::Num(std::f64::consts::E),
                _ => match self.params.get(&name) {
                    Some(&v) => Node::Num(v),
                    None => {
                        return Err(ExprError {
                            message: format!("unknown name {name:?}: the variables are x, y and z, the constants pi and e, and the parameters given in `params`"),
                            ..at
                        })
                    }
                },
            });
        }
        Err(self.err(format!("unexpected {c:?}")))
    }
}

/// The functions made of the others, the vocabulary of distance functions (Quilez's):
/// `length(a, b[, c]) = sqrt(a^2 + b^2 [+ c^2])`, `clamp(v, lo, hi) = min(max(v, lo), hi)`,
/// `smin(a, b, k)`, the polynomial smooth minimum (a union whose seam is rounded over `k`:
/// `h = clamp(1/2 + (b - a) / 2k, 0, 1)`, `b + (a - b) h - k h (1 - h)`), and `smax(a, b, k) =
/// -smin(-a, -b, k)`; and the classic exact distances from a point `(px, py, pz)` (centred at
/// the origin, axes along y; translate by giving `x - cx` for `px`): `sdsphere(p, r) = |p| - r`;
/// `sdbox(p, bx, by, bz)` of half-sizes `b`, with `q = |p| - b` per axis, `|max(q, 0)| +
/// min(max(qx, qy, qz), 0)` (outside, the distance to the nearest corner, edge or face; inside,
/// minus the distance to the nearest face); `sdtorus(p, R, r) = |(|(px, pz)| - R, py)| - r`
/// (the distance to the tube's core circle, less its radius); `sdcylinder(p, r, h)`, capped at
/// `y = -h` and `h`, the box's formula in the plane of `(|(px, pz)| - r, |py| - h)`; and
/// `sdcapsule(p, h, r)`, the distance to the segment from `y = -h` to `h` (to its nearest point,
/// `py` clamped) less `r`. `None` for any other name; the error for a wrong count of arguments.
fn derived(name: &str, args: &[Node], at: usize) -> Option<Result<Node, String>> {
    let bin = |op: char, a: Node, b: Node| Node::Bin(op, Box::new(a), Box::new(b), at);
    let num = Node::Num;
    let neg = |a: Node| Node::Un(F1Or::Neg, Box::new(a));
    let count = |want: &str, ok: bool| {
        (!ok).then(|| format!("{name} takes {want} arguments, not {}", args.len()))
    };
    let smin = |a: Node, b: Node, k: Node| {
        let ratio = bin(
            '/',
            bin('-', b.clone(), a.clone()),
            bin('*', num(2.0), k.clone()),
        );
        let h = bin('m', bin('M', bin('+', num(0.5), ratio), num(0.0)), num(1.0));
        let mix = bin('+', b.clone(), bin('*', bin('-', a, b), h.clone()));
        bin(
            '-',
            mix,
            bin('*', bin('*', k, h.clone()), bin('-', num(1.0), h)),
        )
    };
    let a = |i: usize| args[i].clone();
    let abs = |n: Node| Node::Un(F1Or::F(F1::Abs), Box::new(n));
    let len = |parts: &[Node]| {
        let sq = |n: Node| Node::Bin('^', Box::new(n), Box::new(num(2.0)), at);
        let sum = parts[1..]
            .iter()
            .fold(sq(parts[0].clone()), |s, n| bin('+', s, sq(n.clone())));
        Node::Un(F1Or::F(F1::Sqrt), Box::new(sum))
    };
    // a box's distance from its per-axis excesses q: |max(q, 0)| + min(max of q, 0)
    let box_distance = |q: &[Node]| {
        let outside: Vec<Node> = q.iter().map(|n| bin('M', n.clone(), num(0.0))).collect();
        let most = q[1..]
            .iter()
            .fold(q[0].clone(), |m, n| bin('M', m, n.clone()));
        bin('+', len(&outside), bin('m', most, num(0.0)))
    };
    Some(match name {
        "length" => match count("2 or 3", args.len() == 2 || args.len() == 3) {
            Some(e) => Err(e),
            None => Ok(len(args)),
        },
        "clamp" => match count("3", args.len() == 3) {
            Some(e) => Err(e),
            None => Ok(bin('m', bin('M', a(0), a(1)), a(2))),
        },
        "smin" => match count("3", args.len() == 3) {
            Some(e) => Err(e),
            None => Ok(smin(a(0), a(1), a(2))),
        },
        "smax" => match count("3", args.len() == 3) {
            Some(e) => Err(e),
            None => Ok(neg(smin(neg(a(0)), neg(a(1)), a(2)))),
        },
        "sdsphere" => match count("4", args.len() == 4) {
            Some(e) => Err(e),
            None => Ok(bin('-', len(&[a(0), a(1), a(2)]), a(3))),
        },
        "sdbox" => match count("6", args.len() == 6) {
            Some(e) => Err(e),
            None => {
                let q: Vec<Node> = (0..3).map(|i| bin('-', abs(a(i)), a(i + 3))).collect();
                Ok(box_distance(&q))
            }
        },
        "sdtorus" => match count("5", args.len() == 5) {
            Some(e) => Err(e),
            None => {
                let ring = bin('-', len(&[a(0), a(2)]), a(3));
                Ok(bin('-', len(&[ring, a(1)]), a(4)))
            }
        },
        "sdcylinder" => match count("5", args.len() == 5) {
            Some(e) => Err(e),
            None => Ok(box_distance(&[
                bin('-', len(&[a(0), a(2)]), a(3)),
                bin('-', abs(a(1)), a(4)),
            ])),
        },
        "sdcapsule" => match count("5", args.len() == 5) {
            Some(e) => Err(e),
            None => {
                let along = bin('m', bin('M', a(1), neg(a(3))), a(3));
                Ok(bin('-', len(&[a(0), bin('-', a(1), along), a(2)]), a(4)))
            }
        },
        _ => return None,
    })
}

/// Folds constant subtrees to numbers (so that the program evaluates each once, not per ray),
/// and finds a division by a constant zero.
fn fold(n: Node) -> Result<Node, ExprError> {
    Ok(match n {
        Node::Un(f, a) => {
            let a = fold(*a)?;
            if let Node::Num(v) = a {
                Node::Num(match f {
                    F1Or::Neg => -v,
                    F1Or::F(f) => f.apply(v),
                })
            } else {
                Node::Un(f, Box::new(a))
            }
        }
        Node::Bin(op, a, b, at) => {
            let (a, b) = (fold(*a)?, fold(*b)?);
            if op == '/' && matches!(b, Node::Num(v) if v == 0.0) {
                return Err(ExprError {
                    column: at + 1,
                    message: "division by zero (the divisor is a constant 0)".into(),
                });
            }
            match (&a, &b) {
                (Node::Num(x), Node::Num(y)) => Node::Num(apply2(op, *x, *y)),
                _ => Node::Bin(op, Box::new(a), Box::new(b), at),
            }
        }
        n => n,
    })
}

fn apply2(op: char, a: f64, b: f64) -> f64 {
    match op {
        '+' => a + b,
        '-' => a - b,
        '*' => a * b,
        '/' => a / b,
        'm' => a.min(b),
        'M' => a.max(b),
        _ => a.powf(b),
    }
}

impl F1 {
    fn apply(self, v: f64) -> f64 {
        match self {
            F1::Sqrt => v.sqrt(),
            F1::Abs => v.abs(),
            F1::Sin => v.sin(),
            F1::Cos => v.cos(),
            F1::Tan => v.tan(),
            F1::Exp => v.exp(),
            F1::Log => v.ln(),
        }
    }
}

fn emit(n: &Node, ops: &mut Vec<Op>) {
    match n {
        Node::Num(v) => ops.push(Op::Const(*v)),
        Node::Var(0) => ops.push(Op::X),
        Node::Var(1) => ops.push(Op::Y),
        Node::Var(_) => ops.push(Op::Z),
        Node::Un(f, a) => {
            emit(a, ops);
            ops.push(match f {
                F1Or::Neg => Op::Neg,
                F1Or::F(f) => Op::Fn1(*f),
            });
        }
        Node::Bin('^', a, b, _) if matches!(**b, Node::Num(v) if v == v.round() && v.abs() <= 64.0) =>
        {
            emit(a, ops);
            let Node::Num(v) = **b else { unreachable!() };
            ops.push(Op::PowI(v as i32));
        }
        Node::Bin(op, a, b, _) => {
            emit(a, ops);
            emit(b, ops);
            ops.push(match op {
                '+' => Op::Add,
                '-' => Op::Sub,
                '*' => Op::Mul,
                '/' => Op::Div,
                'm' => Op::Min,
                'M' => Op::Max,
                _ => Op::Pow,
            });
        }
    }
}

/// The arithmetic an [`Expr`] evaluates in.
pub trait Num: Copy {
    /// A constant.
    fn constant(c: f64) -> Self;
    /// `a + b`.
    fn add(self, b: Self) -> Self;
    /// `a - b`.
    fn sub(self, b: Self) -> Self;
    /// `a b`.
    fn mul(self, b: Self) -> Self;
    /// `a / b`.
    fn div(self, b: Self) -> Self;
    /// `-a`.
    fn neg(self) -> Self;
    /// `a^n`.
    fn powi(self, n: i32) -> Self;
    /// `a^b` (for `a > 0`).
    fn powf(self, b: Self) -> Self;
    /// `sqrt a`.
    fn sqrt(self) -> Self;
    /// `|a|`.
    fn abs(self) -> Self;
    /// `sin a`.
    fn sin(self) -> Self;
    /// `cos a`.
    fn cos(self) -> Self;
    /// `tan a`.
    fn tan(self) -> Self;
    /// `e^a`.
    fn exp(self) -> Self;
    /// `ln a`.
    fn ln(self) -> Self;
    /// The smaller.
    fn min(self, b: Self) -> Self;
    /// The larger.
    fn max(self, b: Self) -> Self;
}

impl Num for f64 {
    fn constant(c: f64) -> f64 {
        c
    }
    fn add(self, b: f64) -> f64 {
        self + b
    }
    fn sub(self, b: f64) -> f64 {
        self - b
    }
    fn mul(self, b: f64) -> f64 {
        self * b
    }
    fn div(self, b: f64) -> f64 {
        self / b
    }
    fn neg(self) -> f64 {
        -self
    }
    fn powi(self, n: i32) -> f64 {
        f64::powi(self, n)
    }
    fn powf(self, b: f64) -> f64 {
        f64::powf(self, b)
    }
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    fn sin(self) -> f64 {
        f64::sin(self)
    }
    fn cos(self) -> f64 {
        f64::cos(self)
    }
    fn tan(self) -> f64 {
        f64::tan(self)
    }
    fn exp(self) -> f64 {
        f64::exp(self)
    }
    fn ln(self) -> f64 {
        f64::ln(self)
    }
    fn min(self, b: f64) -> f64 {
        f64::min(self, b)
    }
    fn max(self, b: f64) -> f64 {
        f64::max(self, b)
    }
}

/// An interval `[lo, hi]` holding every value a quantity takes over a box, its ends rounded
/// outward so that floating point cannot shrink it below the truth. `lo > hi` is the empty
/// interval (a function outside its domain everywhere there, as `sqrt` of a negative).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// The least value.
    pub lo: f64,
    /// The greatest value.
    pub hi: f64,
}

impl Interval {
    /// `[lo, hi]`.
    pub fn new(lo: f64, hi: f64) -> Interval {
        Interval { lo, hi }
    }

    const EMPTY: Interval = Interval {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
    };
    const ALL: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// Whether it holds 0.
    pub fn contains_zero(&self) -> bool {
        self.lo <= 0.0 && self.hi >= 0.0
    }

    fn is_empty(&self) -> bool {
        !(self.lo <= self.hi)
    }

    /// Rounded outward by an ulp at each end.
    fn out(lo: f64, hi: f64) -> Interval {
        if !(lo <= hi) {
            return if lo.is_nan() || hi.is_nan() {
                Interval::ALL
            } else {
                Interval::EMPTY
            };
        }
        Interval {
            lo: lo.next_down(),
            hi: hi.next_up(),
        }
    }

    /// The image of a function increasing on the interval.
    fn rising(self, f: impl Fn(f64) -> f64) -> Interval {
        if self.is_empty() {
            return self;
        }
        Interval::out(f(self.lo), f(self.hi))
    }
}

impl Num for Interval {
    fn constant(c: f64) -> Interval {
        Interval { lo: c, hi: c }
    }
    fn add(self, b: Interval) -> Interval {
        if self.is_empty() || b.is_empty() {
            return Interval::EMPTY;
        }
        Interval::out(self.lo + b.lo, self.hi + b.hi)
    }
    fn sub(self, b: Interval) -> Interval {
        if self.is_empty() || b.is_empty() {
            return Interval::EMPTY;
        }
        Interval::out(self.lo - b.hi, self.hi - b.lo)
    }
    fn mul(self, b: Interval) -> Interval {
        if self.is_empty() || b.is_empty() {
            return Interval::EMPTY;
        }
        let p = [
            self.lo * b.lo,
            self.lo * b.hi,
            self.hi * b.lo,
            self.hi * b.hi,
        ];
        // (0 times infinity: the product is unbounded)
        if p.iter().any(|v| v.is_nan()) {
            return Interval::ALL;
        }
        Interval::out(
            p.iter().copied().fold(f64::INFINITY, f64::min),
            p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }
    fn div(self, b: Interval) -> Interval {
        if self.is_empty() || b.is_empty() {
            return Interval::EMPTY;
        }
        if b.contains_zero() {
            return Interval::ALL;
        }
        self.mul(Interval::out(1.0 / b.hi, 1.0 / b.lo))
    }
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
    fn powi(self, n: i32) -> Interval {
        if self.is_empty() {
            return self;
        }
        if n == 0 {
            return Interval::constant(1.0);
        }
        if n < 0 {
            return Interval::constant(1.0).div(self.powi(-n));
        }
        let (a, b) = (self.lo.powi(n), self.hi.powi(n));
        // odd powers rise everywhere, even ones where the base is not negative
        if n % 2 == 1 || self.lo >= 0.0 {
            Interval::out(a, b)
        } else if self.hi <= 0.0 {
            Interval::out(b, a)
        } else {
            Interval::out(0.0, a.max(b))
        }
    }
    fn powf(self, b: Interval) -> Interval {
        // exp(b ln a), for a > 0
        b.mul(self.ln()).exp()
    }
    fn sqrt(self) -> Interval {
        if self.is_empty() || self.hi < 0.0 {
            return Interval::EMPTY;
        }
        Interval::out(self.lo.max(0.0).sqrt(), self.hi.sqrt()).max(Interval::constant(0.0))
    }
    fn abs(self) -> Interval {
        if self.is_empty() || self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            self.neg()
        } else {
            Interval::new(0.0, self.hi.max(-self.lo))
        }
    }
    fn sin(self) -> Interval {
        // cos(a - pi/2)
        self.sub(Interval::constant(std::f64::consts::FRAC_PI_2))
            .cos()
    }
    fn cos(self) -> Interval {
        use std::f64::consts::{PI, TAU};
        if self.is_empty() {
            return self;
        }
        if !(self.hi - self.lo < TAU) {
            return Interval::new(-1.0, 1.0);
        }
        // cos is 1 at 2k pi and -1 at (2k + 1) pi: which of them lie in [lo, hi]
        let (a, b) = (self.lo.cos(), self.hi.cos());
        let (mut lo, mut hi) = (a.min(b), a.max(b));
        let k = (self.lo / TAU).ceil();
        if k * TAU <= self.hi {
            hi = 1.0;
        }
        let k = ((self.lo - PI) / TAU).ceil();
        if k * TAU + PI <= self.hi {
            lo = -1.0;
        }
        Interval::out(lo, hi)
            .max(Interval::constant(-1.0))
            .min(Interval::constant(1.0))
    }
    fn tan(self) -> Interval {
        use std::f64::consts::PI;
        if self.is_empty() {
            return self;
        }
        // increasing between the poles at pi/2 + k pi
        let k = ((self.lo - PI / 2.0) / PI).ceil();
        if k * PI + PI / 2.0 <= self.hi {
            return Interval::ALL;
        }
        self.rising(f64::tan)
    }
    fn exp(self) -> Interval {
        self.rising(f64::exp).max(Interval::constant(0.0))
    }
    fn ln(self) -> Interval {
        if self.is_empty() || self.hi <= 0.0 {
            return Interval::EMPTY;
        }
        Interval::out(
            if self.lo > 0.0 {
                self.lo.ln()
            } else {
                f64::NEG_INFINITY
            },
            self.hi.ln(),
        )
    }
    fn min(self, b: Interval) -> Interval {
        if self.is_empty() || b.is_empty() {
            return Interval::EMPTY;
        }
        Interval::new(self.lo.min(b.lo), self.hi.min(b.hi))
    }
    fn max(self, b: Interval) -> Interval {
        if self.is_empty() || b.is_empty() {
            return Interval::EMPTY;
        }
        Interval::new(self.lo.max(b.lo), self.hi.max(b.hi))
    }
}

/// A value and its gradient with respect to `(x, y, z)`: forward-mode automatic
/// differentiation, each operation applying its derivative's rule (`(ab)' = a'b + ab'`, the
/// chain rule for functions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    /// The value.
    pub v: f64,
    /// `(df/dx, df/dy, df/dz)`.
    pub d: [f64; 3],
}

impl Dual {
    /// The variable `k` (0 for `x`, 1 for `y`, 2 for `z`) at value `v`.
    pub fn var(v: f64, k: usize) -> Dual {
        let mut d = [0.0; 3];
        d[k] = 1.0;
        Dual { v, d }
    }

    /// `f(a)` with `f'(a) = slope`.
    fn chain(self, v: f64, slope: f64) -> Dual {
        Dual {
            v,
            d: self.d.map(|x| x * slope),
        }
    }
}

impl Num for Dual {
    fn constant(c: f64) -> Dual {
        Dual { v: c, d: [0.0; 3] }
    }
    fn add(self, b: Dual) -> Dual {
        Dual {
            v: self.v + b.v,
            d: [0, 1, 2].map(|k| self.d[k] + b.d[k]),
        }
    }
    fn sub(self, b: Dual) -> Dual {
        Dual {
            v: self.v - b.v,
            d: [0, 1, 2].map(|k| self.d[k] - b.d[k]),
        }
    }
    fn mul(self, b: Dual) -> Dual {
        Dual {
            v: self.v * b.v,
            d: [0, 1, 2].map(|k| self.d[k] * b.v + self.v * b.d[k]),
        }
    }
    fn div(self, b: Dual) -> Dual {
        let q = self.v / b.v;
        Dual {
            v: q,
            d: [0, 1, 2].map(|k| (self.d[k] - q * b.d[k]) / b.v),
        }
    }
    fn neg(self) -> Dual {
        self.chain(-self.v, -1.0)
    }
    fn powi(self, n: i32) -> Dual {
        self.chain(self.v.powi(n), n as f64 * self.v.powi(n - 1))
    }
    fn powf(self, b: Dual) -> Dual {
        b.mul(self.ln()).exp()
    }
    fn sqrt(self) -> Dual {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s)
    }
    fn abs(self) -> Dual {
        self.chain(self.v.abs(), if self.v < 0.0 { -1.0 } else { 1.0 })
    }
    fn sin(self) -> Dual {
        self.chain(self.v.sin(), self.v.cos())
    }
    fn cos(self) -> Dual {
        self.chain(self.v.cos(), -self.v.sin())
    }
    fn tan(self) -> Dual {
        let t = self.v.tan();
        self.chain(t, 1.0 + t * t)
    }
    fn exp(self) -> Dual {
        let e = self.v.exp();
        self.chain(e, e)
    }
    fn ln(self) -> Dual {
        self.chain(self.v.ln(), 1.0 / self.v)
    }
    fn min(self, b: Dual) -> Dual {
        if self.v <= b.v {
            self
        } else {
            b
        }
    }
    fn max(self, b: Dual) -> Dual {
        if self.v >= b.v {
            self
        } else {
            b
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Expr, ExprError> {
        let mut p = BTreeMap::new();
        p.insert("a".to_string(), 2.0);
        Expr::parse(s, &p)
    }

    #[test]
    fn values_follow_the_usual_precedence() {
        let cases = [
            ("1 + 2 * 3", 7.0),
            ("-2^2", -4.0),
            ("2^3^2", 512.0),
            ("(1 + 2) * 3", 9.0),
            ("a * x - y / 2", 2.0 * 0.5 - 0.25 / 2.0),
            (
                "min(x, y) + max(x, z) + pow(2, 0.5)",
                0.25 + 0.5 + 2f64.sqrt(),
            ),
            (
                "sqrt(abs(-4)) + exp(0) + log(e) + cos(pi) + sin(0) + tan(0)",
                2.0 + 1.0 + 1.0 - 1.0,
            ),
            ("1e-3 * 1000 + 2.5E1", 26.0),
            ("x^2 + y^2 + z^2 - 1", 0.25 + 0.0625 - 1.0),
            (
                "length(x, y) + length(3, 4, 0) + clamp(5, 0, 1)",
                (0.3125f64).sqrt() + 5.0 + 1.0,
            ),
            // far apart, the smooth minimum is the minimum; where they meet, k/4 below it
            ("smin(x, 3, 0.1) + smax(1, 1, 0.4)", 0.5 + 1.1),
            // from (0.5, 0.25, 0): 0.5590 from the centre; 0.25 outside a box's x face, 0.25
            // inside its y face; the core circle of radius 1 is 1 - 0.5590 away
            ("sdsphere(x, y, z, 0.5)", 0.3125f64.sqrt() - 0.5),
            ("sdbox(x, y, z, 0.25, 1, 1)", 0.25),
            ("sdbox(x, y, z, 1, 0.5, 1)", -0.25),
            // (-0.5, -0.75) from a corner's box: 0.25 and 0.5 beyond its faces
            ("sdbox(x - 1, y - 1, z, 0.25, 0.25, 1)", 0.3125f64.sqrt()),
            ("sdtorus(x, z, y, 1, 0.25)", 1.0 - 0.3125f64.sqrt() - 0.25),
            ("sdcylinder(x, y, z, 0.25, 1)", 0.25),
            ("sdcylinder(x, y, z, 1, 0.1)", 0.15),
            (
                "sdcapsule(x, y, z, 0.1, 0.2)",
                (0.25f64 + 0.0225).sqrt() - 0.2,
            ),
        ];
        for (s, want) in cases {
            let e = parse(s).unwrap();
            let got = e.eval(0.5, 0.25, 0.0);
            assert!((got - want).abs() < 1e-12, "{s}: {got} vs {want}");
        }
        assert!(parse("pi * a").unwrap().is_constant());
    }

    #[test]
    fn errors_name_the_column() {
        let deep = "(".repeat(200);
        for (s, col, what) in [
            ("x + w", 5, "unknown name \"w\""),
            ("x + foo(y)", 5, "unknown function \"foo\""),
            ("x / (2 - 2)", 3, "division by zero"),
            ("x + ", 5, "ends where a value should be"),
            ("(x + y", 7, "expected ')'"),
            ("x $ y", 3, "unexpected '$'"),
            ("min(x)", 1, "min takes 2 argument(s), not 1"),
            (deep.as_str(), 51, "nested more than 100 deep"),
        ] {
            let e = parse(s).unwrap_err();
            assert_eq!(e.column, col, "{s}: {e:?}");
            assert!(e.message.contains(what), "{s}: {e:?}");
        }
    }

    #[test]
    fn intervals_enclose_every_value_and_duals_give_the_gradient() {
        let exprs = [
            "x^2 + y^2 + z^2 - 1",
            "sin(3*x) * cos(2*y) + z^3",
            "sqrt(x^2 + 1) - abs(y) / (z^2 + 1)",
            "exp(x) - log(y^2 + 0.5) + min(x, z) * max(y, z)",
            "(x - y)^4 - pow(z^2 + 1, 0.75) + tan(0.3 * x)",
        ];
        let mut s = 0x1234_5678_9abc_def1u64;
        let mut u = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for src in exprs {
            let e = parse(src).unwrap();
            for _ in 0..300 {
                let c = [u() * 4.0 - 2.0, u() * 4.0 - 2.0, u() * 4.0 - 2.0];
                let w = [u() * 0.5, u() * 0.5, u() * 0.5];
                let iv = |k: usize| Interval::new(c[k] - w[k], c[k] + w[k]);
                let box_ = e.eval(iv(0), iv(1), iv(2));
                for _ in 0..20 {
                    let p = [0, 1, 2].map(|k| c[k] - w[k] + 2.0 * w[k] * u());
                    let v = e.eval(p[0], p[1], p[2]);
                    assert!(
                        v >= box_.lo && v <= box_.hi,
                        "{src} at {p:?}: {v} outside {box_:?}"
                    );
                }
                // the gradient against central differences
                let d = e.eval(Dual::var(c[0], 0), Dual::var(c[1], 1), Dual::var(c[2], 2));
                for k in 0..3 {
                    let h = 1e-6;
                    let (mut a, mut b) = (c, c);
                    a[k] += h;
                    b[k] -= h;
                    let fd = (e.eval(a[0], a[1], a[2]) - e.eval(b[0], b[1], b[2])) / (2.0 * h);
                    assert!(
                        (fd - d.d[k]).abs() < 1e-4 * (1.0 + fd.abs()),
                        "{src} d/d{k} at {c:?}: {} vs {fd}",
                        d.d[k]
                    );
                }
            }
        }
    }
}
