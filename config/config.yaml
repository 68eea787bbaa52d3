# Global settings of the inclpv pipeline. Each system lives in its own file under
# config/systems/; the pipeline picks up every *.yaml there. Validated against
# workflow/schemas/config.schema.yaml.
systems_dir: config/systems
results_dir: results

embedding:
  # Random states drawn in each system's state region to verify A(psi(x)) = df/dx and
  # f(x) = A_s(psi_s(x)) x numerically (besides the symbolic check).
  verify_samples: 2000
  # Largest admissible absolute residual of those identities, relative to the entry scale.
  verify_tolerance: 1.0e-9
  # Grid points per state dimension for the attained range of psi over the state region.
  range_grid: 2001
  # Gauss-Legendre nodes of the path integral rho(x, x*) where no closed form exists.
  quadrature_nodes: 16
  seed: 20211
