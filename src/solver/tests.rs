//! Unit tests of the solver and the root finders on closed-form problems.
