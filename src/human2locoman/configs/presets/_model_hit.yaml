# HIT (paper Table HIT): AdamW lr 2e-5, constant; trained on LocoMan data only. Its auxiliary loss
# predicts the image features at the chunk's end, so samples carry those frames (`future.<view>`).
model: {name: hit}
optimizer: {lr: 2.0e-5}
data: {future_images: true}
