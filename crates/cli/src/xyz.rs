//! Extended XYZ frames.
