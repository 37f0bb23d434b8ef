//! The FMI 2.0 causality/variability/initial table (standard, section 2.2.7).

use crate::{Causality, Initial, Variability};

/// The cell of the table for one (causality, variability) pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum InitialRule {
    /// initial = exact only (default exact).
    A,
    /// initial = approx or calculated (default calculated).
    B,
    /// initial = exact, approx or calculated (default calculated).
    C,
    /// no initial; start required (inputs).
    D,
    /// no initial; no start (independent).
    E,
}

pub(super) fn initial_rule(c: Causality, v: Variability) -> Option<InitialRule> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Parameter, V::Fixed | V::Tunable) => Some(InitialRule::A),
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => Some(InitialRule::B),
        (C::Output | C::Local, V::Constant) => Some(InitialRule::A),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(InitialRule::C),
        (C::Input, V::Discrete | V::Continuous) => Some(InitialRule::D),
        (C::Independent, V::Continuous) => Some(InitialRule::E),
        _ => None,
    }
}

/// The default `initial` of a (causality, variability) pair, `None` where
/// no initial is allowed or the pair is illegal.
pub(crate) fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    match initial_rule(c, v)? {
        InitialRule::A => Some(Initial::Exact),
        InitialRule::B | InitialRule::C => Some(Initial::Calculated),
        InitialRule::D | InitialRule::E => None,
    }
}

pub(super) fn initial_allowed(rule: InitialRule, initial: Initial) -> bool {
    match rule {
        InitialRule::A => initial == Initial::Exact,
        InitialRule::B => matches!(initial, Initial::Approx | Initial::Calculated),
        InitialRule::C => true,
        InitialRule::D | InitialRule::E => false,
    }
}
