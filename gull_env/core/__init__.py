"""The physics core: constants, parameters, coefficients, the RK4 integrator and flight records.

Nothing here imports Gymnasium, the envs or the paper's analysis.
"""
