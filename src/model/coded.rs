//! The Integer codes of the model's options (`model.pump`, `solver.method`...): each option's
//! enum states its codes once, with [`coded!`], and the model and the FMU binding both read
//! them from there.

/// An option chosen by an Integer code.
pub trait Coded: Copy + 'static {
    /// The codes as the messages list them: `0: averaged, 1: pistons`.
    const CODE_LIST: &'static str;

    /// The code of this value.
    fn code(self) -> i32;

    /// The value of `code`, if it is one.
    fn from_code(code: i32) -> Option<Self>;
}

/// Implements [`Coded`] for a fieldless enum, each code written once beside its variant and
/// the word the messages name it by: `coded!(LoadMode { 0 => Mass "mass", 1 => Kinematic
/// "kinematic" });`. Both ways are `match`es (a variant without a code does not compile), and
/// the list is one literal: no table in the binary.
macro_rules! coded {
    ($option:ty {
        $first_code:literal => $first:ident $first_word:literal
        $(, $code:literal => $variant:ident $word:literal)* $(,)?
    }) => {
        impl $crate::model::coded::Coded for $option {
            const CODE_LIST: &'static str = concat!($first_code, ": ", $first_word $(, ", ", $code, ": ", $word)*);

            fn code(self) -> i32 {
                match self {
                    Self::$first => $first_code,
                    $(Self::$variant => $code,)*
                }
            }

            fn from_code(code: i32) -> Option<Self> {
                match code {
                    $first_code => Some(Self::$first),
                    $($code => Some(Self::$variant),)*
                    _ => None,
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
        assert_eq!(Shape::CODE_LIST, "0: round, 1: square");
    }
}
