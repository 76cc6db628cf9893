//! From run-time dimensions to const-generic controllers: [`AnyController`].
//!
//! [`CableController`] is generic over n and m, but which robot runs is known only at run
//! time: a description loaded from a file (interpreted, [`AnyController::interpreted`]) or
//! a name looked up in the generated registry (compiled, [`AnyController::new`]). Both
//! become an [`AnyController`]: one boxed controller behind a variant per supported
//! (n, m) pair ([`SUPPORTED`]). Code that works with any controller
//! ([`ControllerVisitor`]) is then instantiated once per pair, for [`Erased`], instead of
//! once per robot: so the runtime compiles without the generated code, and an edit of one
//! robot recompiles that robot's crate, not the runtime (issue #12, item 4).
//!
//! Each pair costs compile time in every crate that visits controllers, so the list covers
//! the robots a lab builds rather than every pair: planar robots with 4–8 cables and
//! spatial robots with 7–12. The cost at run time is one indirect call per controller
//! method; the arithmetic is the controller's own (bit-identical).

use std::any::Any;
use std::sync::Arc;

use taut_core::control::{
    CableController, ControllerVisitor, Measurements, Mode, Output, Params, Reference,
};

use crate::controller::Interpreted;
use crate::program::{ControllerProgram, ProgramError};

/// The dimensions an [`AnyController`] can hold, in words.
pub const SUPPORTED: &str = "n = 3 with m = 4..=8, n = 6 with m = 7..=12";

/// Whether an [`AnyController`] can hold a controller of `n` coordinates and `m` cables.
pub fn supports(n: usize, m: usize) -> bool {
    matches!((n, m), (3, 4..=8) | (6, 7..=12))
}

/// A controller behind a box, with its dimensions still in the type.
pub struct Erased<const N: usize, const M: usize>(Box<dyn CableController<N, M> + Send>);

impl<const N: usize, const M: usize> Erased<N, M> {
    /// Boxes `controller`.
    pub fn new(controller: impl CableController<N, M> + Send + 'static) -> Self {
        Self(Box::new(controller))
    }
}

impl<const N: usize, const M: usize> CableController<N, M> for Erased<N, M> {
    fn params(&self) -> &Params<N> {
        self.0.params()
    }

    fn params_mut(&mut self) -> &mut Params<N> {
        self.0.params_mut()
    }

    fn params_for(&self, mode: Mode) -> Params<N> {
        self.0.params_for(mode)
    }

    fn period(&self) -> f64 {
        self.0.period()
    }

    fn reset(&mut self, pose: [f64; N]) {
        self.0.reset(pose);
    }

    fn pose(&self) -> [f64; N] {
        self.0.pose()
    }

    fn step(&mut self, measured: &Measurements<M>, reference: &Reference<N>) -> Output<N, M> {
        self.0.step(measured, reference)
    }
}

macro_rules! any_controller {
    ($($variant:ident = ($n:literal, $m:literal)),* $(,)?) => {
        /// A controller of any supported dimensions ([`SUPPORTED`]).
        pub enum AnyController {
            $(
                #[doc = concat!("n = ", stringify!($n), ", m = ", stringify!($m), ".")]
                $variant(Erased<$n, $m>),
            )*
        }

        impl AnyController {
            /// `controller` erased, or `None` if its dimensions are not [`SUPPORTED`].
            pub fn new<const N: usize, const M: usize, C>(controller: C) -> Option<Self>
            where
                C: CableController<N, M> + Send + 'static,
            {
                // The slot's type names N and M; exactly one variant's type matches it.
                let mut slot = Some(Erased::<N, M>::new(controller));
                let any: &mut dyn Any = &mut slot;
                $(
                    if let Some(erased) = any
                        .downcast_mut::<Option<Erased<$n, $m>>>()
                        .and_then(Option::take)
                    {
                        return Some(Self::$variant(erased));
                    }
                )*
                None
            }

            /// The interpreted controller of `program` (its description's default
            /// parameters); an error for dimensions outside [`SUPPORTED`].
            pub fn interpreted(program: Arc<ControllerProgram>) -> Result<Self, ProgramError> {
                match (program.n(), program.m()) {
                    $(($n, $m) => Ok(Self::$variant(Erased::new(
                        Interpreted::<$n, $m>::new(program)?,
                    ))),)*
                    (n, m) => Err(ProgramError::Dimensions { n, m }),
                }
            }

            /// The number of coordinates n.
            pub fn n(&self) -> usize {
                match self {
                    $(Self::$variant(_) => $n,)*
                }
            }

            /// The number of cables m.
            pub fn m(&self) -> usize {
                match self {
                    $(Self::$variant(_) => $m,)*
                }
            }

            /// Calls `visitor` with the controller.
            pub fn visit<V: ControllerVisitor>(self, visitor: V) -> V::Output {
                match self {
                    $(Self::$variant(c) => visitor.visit(c),)*
                }
            }
        }
    };
}

any_controller! {
    N3M4 = (3, 4), N3M5 = (3, 5), N3M6 = (3, 6), N3M7 = (3, 7), N3M8 = (3, 8),
    N6M7 = (6, 7), N6M8 = (6, 8), N6M9 = (6, 9), N6M10 = (6, 10), N6M11 = (6, 11),
    N6M12 = (6, 12),
}

/// Calls `visitor` with an interpreted controller of `program` (the description's default
/// parameters); an error for dimensions outside [`SUPPORTED`].
pub fn visit<V: ControllerVisitor>(
    program: Arc<ControllerProgram>,
    visitor: V,
) -> Result<V::Output, ProgramError> {
    AnyController::interpreted(program).map(|c| c.visit(visitor))
}
