pub mod static_fe;
