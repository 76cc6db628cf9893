//! # taut-generated
//!
//! Generated code only: one module per robot in `robots/`, plus a registry by name.
//! Depends on `taut-core` alone and is `no_std`. Do not edit by hand; regenerate with
//! `taut-gen --all`. (Empty until the modelgen issue lands its emitter.)
#![no_std]
