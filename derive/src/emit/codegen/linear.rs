//! What a program needs beside a linear model's matrices to design on it: the names and
//! indices of its states, inputs and outputs (`linear_NAME::state::beta`), where each sits in
//! the model's own state and input vectors, and the operating point the deviations are taken
//! from (`operating_point(&p)`).

use super::{doc, ident, ix, straight_line, vector_places, Layout};
use crate::linear::{LinearModel, Linearization};
use expr::Pool;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

/// The module `linear_NAME` of one linear model: its dimensions, names, index constants and
/// the positions of its states and inputs in the model's vectors.
pub(super) fn names_module(m: &LinearModel, layout: &Layout, k: usize, ni: usize, no: usize) -> TokenStream {
    let mname = format_ident!("linear_{}", m.name);
    let dd = doc(&format!(
        "Names and indices of linear model `{}`: `state::NAME` indexes its state x (the deviations, in \
         the order of A), `input::NAME` its inputs; `IN_STATE` and `IN_INPUTS` are their positions in \
         the model's own `State` and `Inputs`.",
        m.name
    ));
    let (kl, nil, nol) = (ix(k), ix(ni), ix(no));
    let (states, inputs, outputs) = (&m.state, &m.inputs, &m.outputs);
    let state_consts = index_consts(states);
    let input_consts = index_consts(inputs);
    let positions = |names: &[String], of: &[String], what: &str| -> Option<TokenStream> {
        let at: Option<Vec<_>> = names
            .iter()
            .map(|n| of.iter().position(|s| s == n).map(ix))
            .collect();
        let at = at?;
        let len = ix(names.len());
        let d = doc(&format!(
            "Where each of [{}] sits in the model's {what}.",
            names.join(", ")
        ));
        let cname = format_ident!("IN_{}", what.to_uppercase());
        Some(quote!(#d pub const #cname: [usize; #len] = [#(#at),*];))
    };
    let in_state = positions(states, &layout.state, "state");
    let in_inputs = positions(inputs, &layout.inputs, "inputs");
    quote! {
        #dd
        #[allow(non_upper_case_globals)]
        pub mod #mname {
            /// Number of states.
            pub const N_STATE: usize = #kl;
            /// Number of inputs.
            pub const N_INPUTS: usize = #nil;
            /// Number of outputs.
            pub const N_OUTPUTS: usize = #nol;
            /// State names, in the order of A.
            pub const STATE_NAMES: [&str; #kl] = [#(#states),*];
            /// Input names, in the order of B's columns.
            pub const INPUT_NAMES: [&str; #nil] = [#(#inputs),*];
            /// Output names, in the order of C's rows.
            pub const OUTPUT_NAMES: [&str; #nol] = [#(#outputs),*];
            /// The index of each state in the linear model's state, by name.
            pub mod state {
                #state_consts
            }
            /// The index of each input in the linear model's inputs, by name.
            pub mod input {
                #input_consts
            }
            #in_state
            #in_inputs
        }
    }
}

/// `pub const NAME: usize = i;` for each name.
fn index_consts(names: &[String]) -> TokenStream {
    let idents = names.iter().map(|n| ident(n));
    let at = (0..names.len()).map(ix);
    quote!(#(pub const #idents: usize = #at;)*)
}

/// `operating_point(&p)`: the state and inputs at the spec's operating point (the point every
/// linear model is taken about), at parameters `p`; empty without linear models.
pub(super) fn operating_point(
    pool: &mut Pool,
    layout: &Layout,
    lin: &Linearization,
) -> Result<TokenStream, String> {
    if lin.models.is_empty() {
        return Ok(TokenStream::new());
    }
    let (x, u) = (format_ident!("x"), format_ident!("u"));
    let mut outs = Vec::new();
    let mut places = Vec::new();
    for (name, v) in &lin.point {
        if pool.is_zero(*v) {
            continue; // already 0.0
        }
        if let Some(i) = layout.state.iter().position(|s| s == name) {
            outs.push(*v);
            places.extend(vector_places(&x, 1, i));
        } else if let Some(j) = layout.inputs.iter().position(|s| s == name) {
            outs.push(*v);
            places.extend(vector_places(&u, 1, j));
        }
    }
    let body = straight_line(pool, layout, &outs, &places)?;
    let dd = doc(&format!(
        "The operating point of the linear models ({}): the state and inputs there, at parameters `p` \
         (what the linear models' deviations are taken from; entries the spec leaves free are zero).",
        if lin.description.is_empty() {
            "the spec's [operating_point]"
        } else {
            &lin.description
        }
    ));
    Ok(quote! {
        #dd
        #[allow(non_snake_case, unused_variables, unused_mut, clippy::all)]
        pub fn operating_point(p: &Params) -> (State, Inputs) {
            let mut x: State = [0.0; N_STATE];
            let mut u: Inputs = [0.0; N_INPUTS];
            #body
            (x, u)
        }
    })
}
