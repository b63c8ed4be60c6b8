//! compliance (to be written).
