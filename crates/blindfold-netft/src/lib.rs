//! ATI Net F/T Raw Data Transfer (RDT over UDP) client implementing the ForceSensor trait.
//!
//! (Under construction: this crate is being written.)
#![deny(missing_docs)]
