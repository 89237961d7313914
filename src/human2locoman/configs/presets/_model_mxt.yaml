model: {name: mxt}
