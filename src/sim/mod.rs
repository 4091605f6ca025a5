//! The closed-loop simulator: the thesis chapter 5 experiments, perfect and realistic.
