//! Unit tests of the state-event mechanism ([`super::events::Indicators`]).
