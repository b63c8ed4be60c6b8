//! montecarlo (to be written).
