//! The wire contract's tests, one binary: layouts, validation, the C header in sync.

mod c_header;
mod layout;
mod validate;
