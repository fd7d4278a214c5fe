//! ONNX: a `ReluNet` as `Gemm` (+ `Relu`) nodes, opset 17, float32, batch dimension `batch`.
//!
//! The protobuf is written with `prost`. The messages below are the subset of `onnx.proto`
//! (the ONNX IR schema, same field numbers) that a feed-forward network needs, declared
//! with prost's derive: that needs no `protoc` and no build script, and the same structs read
//! the file back (`read`), which the round-trip test and `--net FILE.onnx` use.

use super::{Dense, NnError, ReluNet};
use prost::Message;

/// `onnx.proto` IR version written (IR 8 goes with opset 17 and every current runtime).
pub const IR_VERSION: i64 = 8;
/// Default-domain opset written.
pub const OPSET: i64 = 17;
const FLOAT: i32 = 1;
const ATTR_INT: i32 = 2;

#[derive(Clone, PartialEq, Message)]
pub struct ModelProto {
    #[prost(int64, tag = "1")]
    pub ir_version: i64,
    #[prost(message, repeated, tag = "8")]
    pub opset_import: Vec<OperatorSetIdProto>,
    #[prost(string, tag = "2")]
    pub producer_name: String,
    #[prost(string, tag = "3")]
    pub producer_version: String,
    #[prost(string, tag = "6")]
    pub doc_string: String,
    #[prost(message, optional, tag = "7")]
    pub graph: Option<GraphProto>,
}

#[derive(Clone, PartialEq, Message)]
pub struct OperatorSetIdProto {
    #[prost(string, tag = "1")]
    pub domain: String,
    #[prost(int64, tag = "2")]
    pub version: i64,
}

#[derive(Clone, PartialEq, Message)]
pub struct GraphProto {
    #[prost(message, repeated, tag = "1")]
    pub node: Vec<NodeProto>,
    #[prost(string, tag = "2")]
    pub name: String,
    #[prost(message, repeated, tag = "5")]
    pub initializer: Vec<TensorProto>,
    #[prost(string, tag = "10")]
    pub doc_string: String,
    #[prost(message, repeated, tag = "11")]
    pub input: Vec<ValueInfoProto>,
    #[prost(message, repeated, tag = "12")]
    pub output: Vec<ValueInfoProto>,
}

#[derive(Clone, PartialEq, Message)]
pub struct NodeProto {
    #[prost(string, repeated, tag = "1")]
    pub input: Vec<String>,
    #[prost(string, repeated, tag = "2")]
    pub output: Vec<String>,
    #[prost(string, tag = "3")]
    pub name: String,
    #[prost(string, tag = "4")]
    pub op_type: String,
    #[prost(message, repeated, tag = "5")]
    pub attribute: Vec<AttributeProto>,
}

#[derive(Clone, PartialEq, Message)]
pub struct AttributeProto {
    #[prost(string, tag = "1")]
    pub name: String,
    #[prost(int64, tag = "3")]
    pub i: i64,
    #[prost(int32, tag = "20")]
    pub r#type: i32,
}

#[derive(Clone, PartialEq, Message)]
pub struct TensorProto {
    #[prost(int64, repeated, tag = "1")]
    pub dims: Vec<i64>,
    #[prost(int32, tag = "2")]
    pub data_type: i32,
    #[prost(float, repeated, tag = "4")]
    pub float_data: Vec<f32>,
    #[prost(string, tag = "8")]
    pub name: String,
}

#[derive(Clone, PartialEq, Message)]
pub struct ValueInfoProto {
    #[prost(string, tag = "1")]
    pub name: String,
    #[prost(message, optional, tag = "2")]
    pub r#type: Option<TypeProto>,
    #[prost(string, tag = "3")]
    pub doc_string: String,
}

#[derive(Clone, PartialEq, Message)]
pub struct TypeProto {
    #[prost(message, optional, tag = "1")]
    pub tensor_type: Option<TensorTypeProto>,
}

#[derive(Clone, PartialEq, Message)]
pub struct TensorTypeProto {
    #[prost(int32, tag = "1")]
    pub elem_type: i32,
    #[prost(message, optional, tag = "2")]
    pub shape: Option<TensorShapeProto>,
}

#[derive(Clone, PartialEq, Message)]
pub struct TensorShapeProto {
    #[prost(message, repeated, tag = "1")]
    pub dim: Vec<Dimension>,
}

#[derive(Clone, PartialEq, Message)]
pub struct Dimension {
    #[prost(oneof = "DimValue", tags = "1, 2")]
    pub value: Option<DimValue>,
}

#[derive(Clone, PartialEq, prost::Oneof)]
pub enum DimValue {
    #[prost(int64, tag = "1")]
    DimValue(i64),
    #[prost(string, tag = "2")]
    DimParam(String),
}

/// Name of the graph input (`[batch, state_dim]`) and output (`[batch, outputs]`).
pub const INPUT: &str = "state";
pub const OUTPUT: &str = "outputs";

fn value_info(name: &str, width: usize, doc: &str) -> ValueInfoProto {
    let dims = vec![
        Dimension { value: Some(DimValue::DimParam("batch".into())) },
        Dimension { value: Some(DimValue::DimValue(width as i64)) },
    ];
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            tensor_type: Some(TensorTypeProto { elem_type: FLOAT, shape: Some(TensorShapeProto { dim: dims }) }),
        }),
        doc_string: doc.into(),
    }
}

/// The model of `net`; `doc` goes into the model's and the input's doc strings.
pub fn model(net: &ReluNet, doc: &str, input_doc: &str) -> ModelProto {
    let mut nodes = Vec::new();
    let mut inits = Vec::new();
    let mut current = INPUT.to_string();
    let depth = net.layers().len();
    for (l, d) in net.layers().iter().enumerate() {
        let (w, b) = (format!("W{l}"), format!("B{l}"));
        inits.push(TensorProto {
            dims: vec![d.out_dim() as i64, d.in_dim() as i64],
            data_type: FLOAT,
            float_data: d.rows().into_iter().flatten().collect(),
            name: w.clone(),
        });
        inits.push(TensorProto {
            dims: vec![d.out_dim() as i64],
            data_type: FLOAT,
            float_data: d.biases().to_vec(),
            name: b.clone(),
        });
        let last = l + 1 == depth;
        let gemm_out = if last && !d.relu { OUTPUT.to_string() } else { format!("gemm{l}") };
        nodes.push(NodeProto {
            input: vec![current.clone(), w, b],
            output: vec![gemm_out.clone()],
            name: format!("layer{l}_gemm"),
            op_type: "Gemm".into(),
            attribute: vec![AttributeProto { name: "transB".into(), i: 1, r#type: ATTR_INT }],
        });
        current = gemm_out;
        if d.relu {
            let relu_out = if last { OUTPUT.to_string() } else { format!("relu{l}") };
            nodes.push(NodeProto {
                input: vec![current.clone()],
                output: vec![relu_out.clone()],
                name: format!("layer{l}_relu"),
                op_type: "Relu".into(),
                attribute: vec![],
            });
            current = relu_out;
        }
    }
    ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![OperatorSetIdProto { domain: String::new(), version: OPSET }],
        producer_name: "magnets".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        doc_string: doc.into(),
        graph: Some(GraphProto {
            node: nodes,
            name: "policy".into(),
            initializer: inits,
            doc_string: doc.into(),
            input: vec![value_info(INPUT, net.in_dim(), input_doc)],
            output: vec![value_info(OUTPUT, net.out_dim(), "")],
        }),
    }
}

/// The ONNX bytes of `net`.
pub fn to_bytes(net: &ReluNet, doc: &str, input_doc: &str) -> Vec<u8> {
    model(net, doc, input_doc).encode_to_vec()
}

/// Read back a model of the form `to_bytes` writes: a chain of `Gemm` (transB = 1, float
/// initializers) nodes, each optionally followed by `Relu`.
pub fn read(bytes: &[u8], path: &str) -> Result<ReluNet, NnError> {
    let bad = |msg: String| NnError::Shape(format!("{path}: {msg}"));
    let m = ModelProto::decode(bytes).map_err(|e| bad(format!("not an ONNX model: {e}")))?;
    let g = m.graph.ok_or_else(|| bad("model has no graph".into()))?;
    let init = |name: &str| g.initializer.iter().find(|t| t.name == name);
    let mut layers: Vec<Dense> = Vec::new();
    for n in &g.node {
        match n.op_type.as_str() {
            "Gemm" => {
                let trans_b = n.attribute.iter().find(|a| a.name == "transB").map_or(0, |a| a.i);
                if trans_b != 1 || n.attribute.iter().any(|a| a.name != "transB") {
                    return Err(bad(format!("node {}: only Gemm with transB = 1 is read", n.name)));
                }
                let (w, b) = match (n.input.get(1).and_then(|i| init(i)), n.input.get(2).and_then(|i| init(i))) {
                    (Some(w), Some(b)) => (w, b),
                    _ => return Err(bad(format!("node {}: weights and bias must be initializers", n.name))),
                };
                if w.dims.len() != 2 || w.data_type != FLOAT || b.data_type != FLOAT {
                    return Err(bad(format!("node {}: need 2-D float weights and float bias", n.name)));
                }
                let (rows, cols) = (w.dims[0] as usize, w.dims[1] as usize);
                if w.float_data.len() != rows * cols {
                    return Err(bad(format!("node {}: weights must be stored as float_data", n.name)));
                }
                let w_rows = w.float_data.chunks(cols).map(<[f32]>::to_vec).collect();
                layers.push(Dense::new(w_rows, b.float_data.clone(), false)?);
            }
            "Relu" => match layers.last_mut() {
                Some(d) if !d.relu => d.relu = true,
                _ => return Err(bad(format!("node {}: Relu must follow a Gemm", n.name))),
            },
            other => return Err(bad(format!("node {}: op {other} is not read (only Gemm and Relu)", n.name))),
        }
    }
    ReluNet::new(layers)
}
