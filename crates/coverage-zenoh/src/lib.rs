pub use zenoh;
