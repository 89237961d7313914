model: {name: mxt_agg}
