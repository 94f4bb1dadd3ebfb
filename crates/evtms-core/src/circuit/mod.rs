//! Circuits: the component library and layouts of its elements, nodes and branches,
//! assembled into networks.

pub mod layout;
pub mod library;

pub use layout::{BranchSpec, Layout, NamedElement, NodeSpec, TopologyError};
pub use library::{ElementError, Library};
