//! BVH reading and writing. (Being written: see reader.rs / writer.rs.)
