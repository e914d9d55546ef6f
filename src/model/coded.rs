//! The Integer codes of the model's options (`model.pump`, `solver.method`...): each option's
//! enum states its codes once, with [`coded!`], and the model and the FMU binding both read
//! them from there.

/// An option chosen by an Integer code.
pub trait Coded: Copy + 'static {
    /// Every value with its code and the word the messages name it by, in code order.
    const CODES: &'static [(i32, Self, &'static str)];

    /// The code of this value.
    fn code(self) -> i32;

    /// The value of `code`, if it is one.
    fn from_code(code: i32) -> Option<Self> {
        Self::CODES.iter().find(|&&(c, _, _)| c == code).map(|&(_, value, _)| value)
    }

    /// The codes as the messages list them: `0: averaged, 1: pistons`.
    fn code_list() -> String {
        Self::CODES.iter().map(|(code, _, word)| format!("{code}: {word}")).collect::<Vec<_>>().join(", ")
    }
}

/// Implements [`Coded`] for a fieldless enum, each code written once beside its variant:
/// `coded!(LoadMode { 0 => Mass "mass", 1 => Kinematic "kinematic" });`. `code` is an
/// exhaustive `match`, so a variant without a code does not compile.
macro_rules! coded {
    ($option:ty { $($code:literal => $variant:ident $word:literal),+ $(,)? }) => {
        impl $crate::model::coded::Coded for $option {
            const CODES: &'static [(i32, Self, &'static str)] = &[$(($code, Self::$variant, $word)),+];

            fn code(self) -> i32 {
                match self {
                    $(Self::$variant => $code),+
                }
            }
        }
    };
}
pub(crate) use coded;

#[cfg(test)]
mod tests {
    use super::Coded;

    #[derive(Clone, Copy, Debug, PartialEq)]
    enum Shape {
        Round,
        Square,
    }
    coded!(Shape { 0 => Round "round", 1 => Square "square" });

    #[test]
    fn codes_go_both_ways_and_list_themselves() {
        for shape in [Shape::Round, Shape::Square] {
            assert_eq!(Shape::from_code(shape.code()), Some(shape));
        }
        assert_eq!(Shape::from_code(2), None);
        assert_eq!(Shape::from_code(-1), None);
        assert_eq!(Shape::code_list(), "0: round, 1: square");
    }
}
