pub use iceoryx2;
