"""The paper's household tasks in simulation: scenes, object sets, substeps, scoring and scripted demonstrators."""
