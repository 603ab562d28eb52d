//! The sections of a generated module, in the order [`super::generate`] joins them: the
//! parameters, the constants, the evaluation functions, the prepared right-hand side, and the
//! `runtime::Model` impl. Each section is a token tree; joined, they are the module's tokens.

use super::{doc, ident, ix, lit, names_list, Bodies};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

/// What the sections of one generated module share: its bodies (and layout), the names of
/// q₂, its title, and its sizes as literals.
pub(super) struct Module<'a> {
    pub b: &'a Bodies,
    /// The independent coordinates' names.
    pub q2: &'a [String],
    /// `title — source`.
    pub title: &'a str,
    /// How many inputs are generalized (the others are kinematic).
    pub n_generalized: usize,
    pub n_l: Literal,
    pub nc_l: Literal,
    pub ns_l: Literal,
    pub nu_l: Literal,
    pub nn_l: Literal,
}

impl Module<'_> {
    /// The module's `use` line, `Params` (one documented field per parameter) and its `Default`.
    pub fn params(&self) -> TokenStream {
        let layout = &self.b.layout;
        let fields: Vec<TokenStream> = layout
            .params
            .iter()
            .map(|(name, _, unit, desc)| {
                let id = ident(name);
                let d = doc(&format!(
                    "{desc}{}{unit}{}",
                    if unit.is_empty() { "" } else { " [" },
                    if unit.is_empty() { "" } else { "]" }
                ));
                quote!(#d pub #id: f64,)
            })
            .collect();
        let defaults: Vec<TokenStream> = layout
            .params
            .iter()
            .map(|(name, v, _, _)| {
                let id = ident(name);
                let l = lit(*v);
                quote!(#id: #l,)
            })
            .collect();
        let params_doc = doc(&format!(
            "Parameters of `{}`, with the spec's values as `Default`.",
            layout.model
        ));
        quote! {
            use ::runtime::model::{as_array, as_array_mut, check_len, to_array as arr, ModelError};

            #params_doc
            #[derive(Clone, Debug, PartialEq)]
            #[allow(non_snake_case)]
            pub struct Params {
                #(#fields)*
            }

            impl Default for Params {
                fn default() -> Self {
                    Params { #(#defaults)* }
                }
            }
        }
    }

    /// `FINGERPRINT`, the sizes, the state, input and parameter names (with the `state` and
    /// `input` index modules), and the `State` and `Inputs` types.
    pub fn constants(&self) -> TokenStream {
        let Module {
            n_l,
            nc_l,
            ns_l,
            nu_l,
            ..
        } = self;
        let layout = &self.b.layout;
        let fingerprint = &self.b.fingerprint;
        let state_names = &layout.state;
        let input_names = &layout.inputs;
        let param_names: Vec<&String> = layout.params.iter().map(|p| &p.0).collect();
        let np_l = ix(param_names.len());
        // `state::beta`, `input::u1`: the index of each by name.
        let by_name = |names: &[String]| -> Vec<TokenStream> {
            names
                .iter()
                .enumerate()
                .map(|(k, n)| {
                    let (id, k) = (ident(n), ix(k));
                    quote!(pub const #id: usize = #k;)
                })
                .collect()
        };
        let (state_index, input_index) = (by_name(state_names), by_name(input_names));
        quote! {
            /// The fingerprint of what this module was generated from (see
            /// `rollgen_derive::codegen::fingerprint`).
            pub const FINGERPRINT: &str = #fingerprint;
            /// Number of coordinates (the first part of the state).
            pub const N_COORDS: usize = #nc_l;
            /// Number of independent coordinates.
            pub const N_INDEPENDENT: usize = #n_l;
            /// Length of the state `[q, q̇₂]`.
            pub const N_STATE: usize = #ns_l;
            /// Number of inputs.
            pub const N_INPUTS: usize = #nu_l;
            /// State names: coordinates, then independent rates.
            pub const STATE_NAMES: [&str; #ns_l] = [#(#state_names),*];
            /// Input names: generalized, then kinematic inputs.
            pub const INPUT_NAMES: [&str; #nu_l] = [#(#input_names),*];
            /// The index of each state in the state vector, by name (`state::beta`).
            #[allow(non_upper_case_globals)]
            pub mod state {
                #(#state_index)*
            }
            /// The index of each input in the input vector, by name.
            #[allow(non_upper_case_globals)]
            pub mod input {
                #(#input_index)*
            }
            /// Parameter names.
            pub const PARAM_NAMES: [&str; #np_l] = [#(#param_names),*];
            /// The state `[q, q̇₂]`.
            pub type State = [f64; #ns_l];
            /// The inputs.
            pub type Inputs = [f64; #nu_l];
        }
    }

    /// The functions `mass_matrix`, `forcing`, `velocities` and `energy`, with their docs.
    pub fn evaluations(&self) -> TokenStream {
        let Module { n_l, nc_l, .. } = self;
        let layout = &self.b.layout;
        let (mass_body, force_body) = (&self.b.mass, &self.b.forcing);
        let (vel_body, energy_body) = (&self.b.velocities, &self.b.energy);
        let nc = layout.n_coords;
        let mass_doc = doc(&format!("M̄(q), row-major over q₂ = [{}].", names_list(self.q2)));
        let force_doc = doc(&format!(
            "The forcing B̄ u + R − N̄ of the rows q₂ = [{}]; u = [{}], ud = their rates.",
            names_list(self.q2),
            names_list(&layout.inputs)
        ));
        let vel_doc = doc(&format!(
            "q̇ of every coordinate [{}] from the velocity map C(q) q̇₂ + d.",
            names_list(&layout.state[..nc])
        ));
        quote! {
            #mass_doc
            #[allow(non_snake_case, unused_variables, clippy::all)]
            pub fn mass_matrix(p: &Params, x: &State, out: &mut [[f64; #n_l]; #n_l]) {
                #mass_body
            }

            #force_doc
            #[allow(non_snake_case, unused_variables, clippy::all)]
            pub fn forcing(p: &Params, x: &State, u: &Inputs, ud: &Inputs, out: &mut [f64; #n_l]) {
                #force_body
            }

            #vel_doc
            #[allow(non_snake_case, unused_variables, clippy::all)]
            pub fn velocities(p: &Params, x: &State, u: &Inputs, out: &mut [f64; #nc_l]) {
                #vel_body
            }

            /// The total energy T + V.
            #[allow(non_snake_case, unused_variables, clippy::all)]
            pub fn energy(p: &Params, x: &State, u: &Inputs) -> f64 {
                #energy_body
                energy
            }
        }
    }

    /// `Prepared` (the parameters and their parameter-only terms), `rhs` and `rhs_prepared`.
    pub fn prepared_rhs(&self) -> TokenStream {
        let Module { n_l, nc_l, .. } = self;
        let (rhs_pre, rhs_hoisted, rhs_rest) = (&self.b.rhs_pre, &self.b.rhs_hoisted, &self.b.rhs_rest);
        quote! {
            /// The parameters with what the right-hand side computes from them alone (products
            /// of parameters, sines and cosines of parameter angles): [`rhs_prepared`] reads them
            /// instead of computing them on every evaluation.
            #[derive(Clone, Debug, PartialEq)]
            #[allow(non_snake_case)]
            pub struct Prepared {
                pub p: Params,
                #(#rhs_hoisted: f64,)*
            }

            impl Prepared {
                #[allow(non_snake_case, unused_variables, clippy::all)]
                pub fn new(p: &Params) -> Prepared {
                    #rhs_pre
                    Prepared { p: p.clone(), #(#rhs_hoisted,)* }
                }
            }

            /// ẋ = [q̇, ν̇]: the velocity map, and M̄ ν̇ = B̄ u + R − N̄ solved by Cholesky.
            #[allow(non_snake_case, unused_variables, clippy::all)]
            pub fn rhs(p: &Params, x: &State, u: &Inputs, ud: &Inputs, dx: &mut State) -> Result<(), ModelError> {
                rhs_prepared(&Prepared::new(p), x, u, ud, dx)
            }

            /// [`rhs`] with the parameter-only terms of [`Prepared`]: the same operations, so
            /// the same bits.
            #[allow(non_snake_case, unused_variables, clippy::all)]
            pub fn rhs_prepared(pp: &Prepared, x: &State, u: &Inputs, ud: &Inputs, dx: &mut State) -> Result<(), ModelError> {
                let p = &pp.p;
                #(let #rhs_hoisted = pp.#rhs_hoisted;)*
                let mut mm = [[0.0f64; #n_l]; #n_l];
                let mut f = [0.0f64; #n_l];
                #rhs_rest
                ::runtime::linalg::solve_spd(&mut mm, &mut f)?;
                dx[#nc_l..].copy_from_slice(&f);
                Ok(())
            }
        }
    }

    /// The unit struct `Model` and its `runtime::Model` impl, with the linear models' entries
    /// and dispatch (from `linear_parts`).
    pub fn model_impl(&self, linear_consts: &[TokenStream], linear_dispatch: &TokenStream) -> TokenStream {
        let layout = &self.b.layout;
        let nu = layout.inputs.len();
        let n_generalized = self.n_generalized;
        let kinematic: Vec<bool> = (0..nu).map(|j| j >= n_generalized).collect();
        let model_doc = doc(&format!(
            "`{}` as a `runtime::Model`: {}",
            layout.model, self.title
        ));
        let name = &layout.model;
        let param_slices = self.trait_param_slices();
        let velocities_linear = self.trait_velocities_linear(linear_dispatch);
        let param_access = self.trait_param_access();
        let evaluations = self.trait_evaluations();
        quote! {
            #model_doc
            #[derive(Clone, Copy, Debug, Default)]
            pub struct Model;

            impl ::runtime::Model for Model {
                type Params = Params;
                const NAME: &'static str = #name;
                const FINGERPRINT: &'static str = FINGERPRINT;
                const STATE_NAMES: &'static [&'static str] = &STATE_NAMES;
                const INPUT_NAMES: &'static [&'static str] = &INPUT_NAMES;
                const PARAM_NAMES: &'static [&'static str] = &PARAM_NAMES;
                const KINEMATIC_INPUTS: &'static [bool] = &[#(#kinematic),*];
                const N_COORDS: usize = N_COORDS;
                const N_INDEPENDENT: usize = N_INDEPENDENT;
                const LINEAR: &'static [(&'static str, usize, usize, usize)] = &[#(#linear_consts),*];

                #param_slices
                #velocities_linear
                #param_access
                #evaluations
            }
        }
    }

    /// The `Model` impl's `params_from_slice` and `params_to_slice`.
    fn trait_param_slices(&self) -> TokenStream {
        let layout = &self.b.layout;
        let from_fields: Vec<TokenStream> = layout
            .params
            .iter()
            .enumerate()
            .map(|(i, (name, _, _, _))| {
                let id = ident(name);
                let i = ix(i);
                quote!(#id: v[#i],)
            })
            .collect();
        let to_fields: Vec<TokenStream> = layout
            .params
            .iter()
            .map(|(name, _, _, _)| {
                let id = ident(name);
                quote!(p.#id)
            })
            .collect();
        let np_l = ix(layout.params.len());
        quote! {
            fn params_from_slice(s: &[f64]) -> Result<Params, ModelError> {
                let v: [f64; #np_l] = arr("parameters", s)?;
                Ok(Params { #(#from_fields)* })
            }

            fn params_to_slice(p: &Params, out: &mut [f64]) -> Result<(), ModelError> {
                check_len("parameters", out, #np_l)?;
                out.copy_from_slice(&[#(#to_fields),*]);
                Ok(())
            }
        }
    }

    /// The `Model` impl's `velocities` and `linear` (the dispatch given).
    fn trait_velocities_linear(&self, linear_dispatch: &TokenStream) -> TokenStream {
        let nc_l = &self.nc_l;
        quote! {
            fn velocities(p: &Params, x: &[f64], u: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
                let x: State = arr("state", x)?;
                let u: Inputs = arr("inputs", u)?;
                check_len("velocities", out, #nc_l)?;
                let mut o = [0.0; #nc_l];
                velocities(p, &x, &u, &mut o);
                out.copy_from_slice(&o);
                Ok(())
            }

            #[allow(unused_variables)]
            fn linear(p: &Params, name: &str, a: &mut [f64], b: &mut [f64], c: &mut [f64], d: &mut [f64]) -> Result<bool, ModelError> {
                #linear_dispatch
            }
        }
    }

    /// The `Model` impl's `set_param` and `param`, by name.
    fn trait_param_access(&self) -> TokenStream {
        let layout = &self.b.layout;
        let set_arms: Vec<TokenStream> = layout
            .params
            .iter()
            .map(|(name, _, _, _)| {
                let id = ident(name);
                quote!(#name => p.#id = value,)
            })
            .collect();
        let get_arms: Vec<TokenStream> = layout
            .params
            .iter()
            .map(|(name, _, _, _)| {
                let id = ident(name);
                quote!(#name => Some(p.#id),)
            })
            .collect();
        quote! {
            fn set_param(p: &mut Params, name: &str, value: f64) -> bool {
                match name {
                    #(#set_arms)*
                    _ => return false,
                }
                true
            }

            fn param(p: &Params, name: &str) -> Option<f64> {
                match name {
                    #(#get_arms)*
                    _ => None,
                }
            }
        }
    }

    /// The `Model` impl's `mass_matrix`, `forcing`, `rhs`, `prepare`, `rhs_prepared` and
    /// `energy` over slices, calling the module's functions.
    fn trait_evaluations(&self) -> TokenStream {
        let Module { n_l, ns_l, nn_l, .. } = self;
        quote! {
            fn mass_matrix(p: &Params, x: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
                let x: State = arr("state", x)?;
                check_len("mass matrix", out, #nn_l)?;
                let mut m = [[0.0; #n_l]; #n_l];
                mass_matrix(p, &x, &mut m);
                ::runtime::model::flatten(&m, out);
                Ok(())
            }

            fn forcing(p: &Params, x: &[f64], u: &[f64], ud: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
                let x: State = arr("state", x)?;
                let u: Inputs = arr("inputs", u)?;
                let ud: Inputs = arr("input rates", ud)?;
                let mut o = [0.0; #n_l];
                check_len("forcing", out, #n_l)?;
                forcing(p, &x, &u, &ud, &mut o);
                out.copy_from_slice(&o);
                Ok(())
            }

            fn rhs(p: &Params, x: &[f64], u: &[f64], ud: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
                let x: State = arr("state", x)?;
                let u: Inputs = arr("inputs", u)?;
                let ud: Inputs = arr("input rates", ud)?;
                check_len("state derivative", dx, #ns_l)?;
                let mut d = [0.0; #ns_l];
                rhs(p, &x, &u, &ud, &mut d)?;
                dx.copy_from_slice(&d);
                Ok(())
            }

            type Prepared = Prepared;
            fn prepare(p: &Params) -> Prepared {
                Prepared::new(p)
            }
            fn rhs_prepared(pp: &Prepared, x: &[f64], u: &[f64], ud: &[f64], dx: &mut [f64]) -> Result<(), ModelError> {
                let x: &State = as_array("state", x)?;
                let u: &Inputs = as_array("inputs", u)?;
                let ud: &Inputs = as_array("input rates", ud)?;
                let dx: &mut State = as_array_mut("state derivative", dx)?;
                rhs_prepared(pp, x, u, ud, dx)
            }

            fn energy(p: &Params, x: &[f64], u: &[f64]) -> Result<f64, ModelError> {
                let x: State = arr("state", x)?;
                let u: Inputs = arr("inputs", u)?;
                Ok(energy(p, &x, &u))
            }
        }
    }
}
