//! How enums travel: as `u32` codes in `#[repr(C)]` payloads, so that other
//! languages read them. `wire_enum!` declares such an enum once and derives
//! its `code()`, `from_code()` and the list of its variants.

/// Declares a `#[repr(u32)]` enum with explicit codes, and its conversions.
macro_rules! wire_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $name:ident {
            $($(#[$variant_meta:meta])* $variant:ident = $code:literal,)+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[repr(u32)]
        $vis enum $name {
            $($(#[$variant_meta])* $variant = $code,)+
        }

        impl $name {
            /// Every variant, in code order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The code this variant travels as.
            pub fn code(self) -> u32 {
                self as u32
            }

            /// The variant a code stands for; none for an unknown code.
            pub fn from_code(code: u32) -> Option<$name> {
                match code {
                    $($code => Some($name::$variant),)+
                    _ => None,
                }
            }
        }
    };
}

pub(crate) use wire_enum;
