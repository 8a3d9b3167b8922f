//! Visiting order of the main segments (paper, section 2.2).
