//! Potential-energy mesh stiffness (stub: being written).
