//! Controller gains (Tables I and II of seed 000 as named profiles).
