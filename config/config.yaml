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

synthesis:
  solver: CLARABEL
  # passed to the solver through cvxpy (Clarabel's names)
  solver_options: {tol_gap_abs: 1.0e-9, tol_gap_rel: 1.0e-9, tol_feas: 1.0e-9, max_iter: 400}
  # strictness margin of the LMIs: bounded-real block <= -margin I, [[X, I], [I, Y]] >= margin I
  lmi_margin: 1.0e-7
  # the returned point is accepted when no LMI is violated by more than this (relative eigenvalue)
  check_tolerance: 1.0e-6
  # the reconstructed closed loop must satisfy the bounded-real LMI to this (relative eigenvalue)
  reconstruction_tolerance: 1.0e-6
  # re-solves in coordinates balancing the last X, Y; stop when gamma improves by less than
  max_refinements: 8
  improvement_tolerance: 1.0e-5
  # ... for this many consecutive solves (the best checked point is kept)
  patience: 2
  # delivered controller: gamma = (1 + backoff) gamma_opt, minimising the size of X and Y
  backoff: 0.03

analysis:
  # frozen-parameter grids over P (points per scheduling variable)
  frozen_grid: 41
  lti_grid: 21
  # relative tolerance of the certified checks
  certificate_tolerance: 1.0e-6
