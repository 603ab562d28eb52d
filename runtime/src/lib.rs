//! The rollgen runtime: the `Model` trait the generated code implements, integrators and
//! controllers. Empty until the code generation and runtime issues land.
