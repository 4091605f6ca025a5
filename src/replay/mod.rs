//! Flight replay: a self-contained 3D HTML animation of a simulated or logged flight (thesis chapter 6).
