"""Learning: state graphs, the SAGEConv estimator of V_AP, training and batched inference."""
