//! One module per subcommand.

pub mod artmap;
pub mod campaign;
pub mod cell;
pub mod ekb;
pub mod emulate;
pub mod insert;
pub mod pkb;
pub mod report;
pub mod sim;
