//! Named per-point or per-cell data arrays, as VTK files carry them.

use vtkio::model::{Attribute, DataArray, ElementType, IOBuffer};

/// The numbers of a [`Field`], in the type they are written with.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldValues {
    /// Floating-point values.
    F64(Vec<f64>),
    /// Integers.
    I32(Vec<i32>),
    /// Bytes (such as RGB colour).
    U8(Vec<u8>),
}

/// A named data array with `components` numbers per point or cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// The array's name in the file.
    pub name: String,
    /// Values per point or cell.
    pub components: u32,
    /// The values, `components` per point or cell.
    pub values: FieldValues,
}

impl Field {
    /// An array of floating-point values.
    pub fn f64(name: &str, components: u32, values: Vec<f64>) -> Self {
        Field { name: name.into(), components, values: FieldValues::F64(values) }
    }
    /// An array of one integer per point or cell.
    pub fn i32(name: &str, values: Vec<i32>) -> Self {
        Field { name: name.into(), components: 1, values: FieldValues::I32(values) }
    }
    /// An array of bytes.
    pub fn u8(name: &str, components: u32, values: Vec<u8>) -> Self {
        Field { name: name.into(), components, values: FieldValues::U8(values) }
    }

    /// Number of tuples (points or cells) this field covers.
    pub fn tuples(&self) -> usize {
        let n = match &self.values {
            FieldValues::F64(v) => v.len(),
            FieldValues::I32(v) => v.len(),
            FieldValues::U8(v) => v.len(),
        };
        n / self.components.max(1) as usize
    }

    pub(crate) fn to_attribute(&self) -> Attribute {
        let buf: IOBuffer = match &self.values {
            FieldValues::F64(v) => v.clone().into(),
            FieldValues::I32(v) => v.clone().into(),
            FieldValues::U8(v) => v.clone().into(),
        };
        let elem = if self.components == 1 { ElementType::Scalars { num_comp: 1, lookup_table: None } } else { ElementType::Generic(self.components) };
        Attribute::DataArray(DataArray { name: self.name.clone(), elem, data: buf })
    }
}
