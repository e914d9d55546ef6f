//! Variable metadata as modelDescription.xml declares it (the binding's table is generated
//! from the XML by build.rs), and the FMI 2.0 rules on when a variable may be set.

use super::state::InstanceState;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
    /// Inputs and independent variables, which carry no `initial`.
    None,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    None,
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'static str),
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub value_reference: u32,
    pub kind: Kind,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Initial,
    pub start: Start,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Variable {
    /// Whether `fmi2Set*` may write this variable in `state` (FMI 2.0 section 4.2.4, the
    /// footnotes of the state table); `Err` says why not.
    pub fn settable_in(&self, state: InstanceState) -> Result<(), String> {
        use InstanceState::*;
        let not_constant = self.variability != Variability::Constant;
        let is_input = self.causality == Causality::Input;
        let allowed = match state {
            Instantiated => not_constant && (is_input || matches!(self.initial, Initial::Exact | Initial::Approx)),
            InitializationMode => not_constant && (is_input || self.initial == Initial::Exact),
            StepComplete | EventMode => {
                is_input || (self.causality == Causality::Parameter && self.variability == Variability::Tunable)
            }
            // Between events only continuous inputs may change.
            ContinuousTimeMode => is_input && self.variability == Variability::Continuous,
            _ => false,
        };
        if allowed {
            return Ok(());
        }
        let rule = match state {
            Instantiated => "only variables with a start value (initial exact or approx) and inputs",
            InitializationMode => "only variables with initial=\"exact\" and inputs",
            StepComplete | EventMode => "only inputs and tunable parameters",
            ContinuousTimeMode => "only continuous inputs",
            ConfigurationMode => "only structural parameters (fmi3SetUInt64)",
            _ => "no variable",
        };
        Err(format!(
            "variable '{}' (causality {:?}, variability {:?}) cannot be set in state {:?}: {rule} may be set there",
            self.name, self.causality, self.variability, state
        ))
    }

    /// Checks a value against the declared min/max; `Err` names the bound.
    pub fn check_range(&self, value: f64) -> Result<(), String> {
        if let Some(min) = self.min
            && value < min
        {
            return Err(format!("{} = {value} is below its minimum {min}", self.name));
        }
        if let Some(max) = self.max
            && value > max
        {
            return Err(format!("{} = {value} is above its maximum {max}", self.name));
        }
        Ok(())
    }
}

/// Index of the variables of each FMI type by value reference: one table lookup for the
/// value references up to [`VariableIndex::DENSE_LIMIT`] (every getter and setter checks
/// each value reference of its call), a binary search above.
#[derive(Clone, Debug)]
pub struct VariableIndex {
    /// Per type, by value reference: the position in the variable table plus one, 0 for
    /// none; as long as the largest value reference below the limit, plus one.
    dense: [Box<[u32]>; 4],
    /// Per type, the (value reference, position) of the value references from the limit
    /// on, sorted by value reference.
    sparse: [Box<[(u32, usize)]>; 4],
}

impl VariableIndex {
    /// Value references below this are found in a table (4 bytes each per type, up to the
    /// largest one in use), those above by a binary search.
    pub const DENSE_LIMIT: u32 = 1 << 12;

    pub fn new(variables: &'static [Variable]) -> Self {
        let mut dense: [Vec<u32>; 4] = Default::default();
        let mut sparse: [Vec<(u32, usize)>; 4] = Default::default();
        for (i, v) in variables.iter().enumerate() {
            let (slot, vr) = (Self::slot(v.kind), v.value_reference);
            if vr < Self::DENSE_LIMIT {
                let table = &mut dense[slot];
                if table.len() <= vr as usize {
                    table.resize(vr as usize + 1, 0);
                }
                // An alias (a second variable with the same type and value reference) is
                // found as the first one.
                if table[vr as usize] == 0 {
                    table[vr as usize] = i as u32 + 1;
                }
            } else {
                sparse[slot].push((vr, i));
            }
        }
        for list in &mut sparse {
            // Stable: of aliases, the first in the table comes first.
            list.sort_by_key(|&(vr, _)| vr);
            list.dedup_by_key(|&mut (vr, _)| vr);
        }
        Self { dense: dense.map(Vec::into_boxed_slice), sparse: sparse.map(Vec::into_boxed_slice) }
    }

    fn slot(kind: Kind) -> usize {
        match kind {
            Kind::Real => 0,
            Kind::Integer => 1,
            Kind::Boolean => 2,
            Kind::String => 3,
        }
    }

    /// Position in the variable table of the `kind` variable with value reference `vr`.
    #[inline]
    pub fn find(&self, kind: Kind, vr: u32) -> Option<usize> {
        let slot = Self::slot(kind);
        if let Some(&entry) = self.dense[slot].get(vr as usize) {
            return (entry as usize).checked_sub(1);
        }
        if vr < Self::DENSE_LIMIT {
            return None;
        }
        let list = &self.sparse[slot];
        list.binary_search_by_key(&vr, |&(r, _)| r).ok().map(|i| list[i].1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const fn var(causality: Causality, variability: Variability, initial: Initial) -> Variable {
        Variable {
            name: "x",
            value_reference: 1,
            kind: Kind::Real,
            causality,
            variability,
            initial,
            start: Start::Real(0.0),
            min: Some(-1.0),
            max: Some(2.0),
        }
    }

    #[test]
    fn set_rules_follow_the_state_table_footnotes() {
        use InstanceState::*;
        let fixed = var(Causality::Parameter, Variability::Fixed, Initial::Exact);
        let tunable = var(Causality::Parameter, Variability::Tunable, Initial::Exact);
        let input = var(Causality::Input, Variability::Continuous, Initial::None);
        let output = var(Causality::Output, Variability::Continuous, Initial::Calculated);
        for state in [Instantiated, InitializationMode] {
            assert!(fixed.settable_in(state).is_ok());
            assert!(input.settable_in(state).is_ok());
            assert!(output.settable_in(state).is_err());
        }
        assert!(fixed.settable_in(StepComplete).is_err());
        assert!(tunable.settable_in(StepComplete).is_ok());
        assert!(input.settable_in(StepComplete).is_ok());
        for state in [StepFailed, Terminated, Error] {
            assert!(input.settable_in(state).is_err());
        }
        let approx = var(Causality::Local, Variability::Continuous, Initial::Approx);
        assert!(approx.settable_in(Instantiated).is_ok());
        assert!(approx.settable_in(InitializationMode).is_err());
    }

    #[test]
    fn range_checks_name_the_bound() {
        let v = var(Causality::Input, Variability::Continuous, Initial::None);
        assert!(v.check_range(0.5).is_ok());
        assert!(v.check_range(-1.5).unwrap_err().contains("minimum"));
        assert!(v.check_range(2.5).unwrap_err().contains("maximum"));
    }

    #[test]
    fn the_index_finds_every_variable_by_type_and_value_reference() {
        const fn named(name: &'static str, value_reference: u32, kind: Kind) -> Variable {
            Variable { name, value_reference, kind, ..var(Causality::Local, Variability::Continuous, Initial::None) }
        }
        static VARIABLES: [Variable; 7] = [
            named("a", 3, Kind::Real),
            named("b", 0, Kind::Real),
            named("c", 3, Kind::Integer),
            named("alias of a", 3, Kind::Real),
            named("far", 1 << 20, Kind::Real),
            named("far alias", 1 << 20, Kind::Real),
            named("at the limit", VariableIndex::DENSE_LIMIT, Kind::Boolean),
        ];
        let index = VariableIndex::new(&VARIABLES);
        assert_eq!(index.find(Kind::Real, 3), Some(0));
        assert_eq!(index.find(Kind::Real, 0), Some(1));
        assert_eq!(index.find(Kind::Integer, 3), Some(2));
        assert_eq!(index.find(Kind::Real, 1 << 20), Some(4));
        assert_eq!(index.find(Kind::Boolean, VariableIndex::DENSE_LIMIT), Some(6));
        for (kind, vr) in [
            (Kind::Real, 1),
            (Kind::Real, 4),
            (Kind::Integer, 0),
            (Kind::Boolean, 3),
            (Kind::String, 0),
            (Kind::Real, VariableIndex::DENSE_LIMIT - 1),
            (Kind::Real, VariableIndex::DENSE_LIMIT),
            (Kind::Real, (1 << 20) + 1),
            (Kind::Real, u32::MAX),
        ] {
            assert_eq!(index.find(kind, vr), None, "{kind:?} {vr}");
        }
    }
}
