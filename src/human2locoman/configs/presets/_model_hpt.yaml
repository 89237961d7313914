model: {name: hpt}
