//! The `fuzzy!` macro: a thin shell over `fuzzyc`'s code generator.
#![warn(missing_docs, rust_2018_idioms, unused_qualifications)]

use proc_macro::TokenStream;

/// Compiles FCL into a fixed-point `no_std` controller (see the `fuzzyc` crate).
#[proc_macro]
pub fn fuzzy(input: TokenStream) -> TokenStream {
    let _ = input;
    quote::quote!(compile_error!("fuzzy!: the code generator is not built yet");).into()
}
