//! Field shapes that several request types share (a leaf: no imports from the crate).

use serde::Deserialize;

/// A field that is either a name (a string) or an object `T`: a bridge, its material and water
/// (`request`), a vehicle class (`catalogue`). Unlike a derived `untagged` enum, which answers
/// every mistake in the object with "data did not match any variant", the object's own error (an
/// unknown or missing field, a wrong type) is reported as it is, with its path.
pub(crate) enum NameOr<T> {
    Name(String),
    Object(T),
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for NameOr<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Either<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for Either<T> {
            type Value = NameOr<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a name (a string) or an object")
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<NameOr<T>, E> {
                Ok(NameOr::Name(s.to_owned()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<NameOr<T>, A::Error> {
                T::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(NameOr::Object)
            }
        }
        d.deserialize_any(Either(std::marker::PhantomData))
    }
}
