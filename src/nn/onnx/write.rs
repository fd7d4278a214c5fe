//! Writing a `ReluNet` as ONNX: `Gemm` (+ `Relu`) nodes, opset 17, float32, batch dimension
//! `batch`.

use super::proto::*;
use crate::nn::ReluNet;
use prost::Message;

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
            ..Default::default()
        });
        inits.push(TensorProto {
            dims: vec![d.out_dim() as i64],
            data_type: FLOAT,
            float_data: d.biases().to_vec(),
            name: b.clone(),
            ..Default::default()
        });
        let last = l + 1 == depth;
        let gemm_out = if last && !d.relu { OUTPUT.to_string() } else { format!("gemm{l}") };
        nodes.push(NodeProto {
            input: vec![current.clone(), w, b],
            output: vec![gemm_out.clone()],
            name: format!("layer{l}_gemm"),
            op_type: "Gemm".into(),
            attribute: vec![AttributeProto { name: "transB".into(), i: 1, r#type: ATTR_INT, ..Default::default() }],
            domain: String::new(),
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
                domain: String::new(),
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
