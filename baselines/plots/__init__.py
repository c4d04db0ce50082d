"""Figures of the thesis' problems, one module per problem family (matplotlib, Agg canvases)."""
