pub fn x(){}
pub mod gpu;
