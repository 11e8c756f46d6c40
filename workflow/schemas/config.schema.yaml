$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Config of the gridshell study (config/README.md explains every key). Unknown keys are
  errors everywhere; missing keys take the defaults given here.
type: object
additionalProperties: false
required: [targets]

definitions:
  rods:
    description: >
      Total rod count 2n of a gridshell; n rods per direction must be odd and >= 5, so the
      count must be even, not a multiple of 4, and >= 10 (10, 14, 18, 22, 26, ...).
    type: integer
    minimum: 10
    multipleOf: 2
    not: {multipleOf: 4}
  optimizers:
    description: Optimizers to run ("ga" the paper's genetic algorithm, "cmaes" CMA-ES).
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: string, enum: [ga, cmaes]}
  surface:
    description: >
      A paper target {kind: hemisphere|paraboloid|gaussian|semi-ellipsoid} with optional
      parameter overrides (r_F, h_P, A_G, sigma, a_E, b_E, c_E in m), or a formula target
      {formula: "z(x, y) in m", a: semi-axis along x in m, b: semi-axis along y in m}.
    type: object
    additionalProperties: false
    properties:
      kind: {type: string, enum: [hemisphere, paraboloid, gaussian, semi-ellipsoid, formula]}
      formula: {type: string, minLength: 1, description: "height z = f(x, y) in m; x, y in m"}
      a: {type: number, exclusiveMinimum: 0, description: "final boundary semi-axis along x (m)"}
      b: {type: number, exclusiveMinimum: 0, description: "final boundary semi-axis along y (m)"}
      r_F: {type: number, exclusiveMinimum: 0, description: "radius of the final boundary (m)"}
      h_P: {type: number, exclusiveMinimum: 0, description: "paraboloid height (m)"}
      A_G: {type: number, exclusiveMinimum: 0, description: "Gaussian amplitude (m)"}
      sigma: {type: number, exclusiveMinimum: 0, description: "Gaussian width (m)"}
      a_E: {type: number, exclusiveMinimum: 0, description: "semi-ellipsoid semi-axis along x (m)"}
      b_E: {type: number, exclusiveMinimum: 0, description: "semi-ellipsoid semi-axis along y (m)"}
      c_E: {type: number, exclusiveMinimum: 0, description: "semi-ellipsoid height (m)"}
    oneOf:
      - required: [kind]
        not: {required: [formula]}
      - required: [formula, a, b]
  rod:
    description: >
      Material and cross-section of every rod: a named preset and/or fields that override it
      (gridshell.mechanics.presets, config/README.md); lengths in m, moduli and strengths in Pa.
      A rectangle is width b (in the shell surface) by height h (normal to it); a non-round
      section is simulated with the full (twisting) model.
    type: object
    additionalProperties: false
    properties:
      preset: {type: string, enum: [paper-rod, gfrp-tube, timber-lath]}
      shape: {type: string, enum: [circle, tube, rectangle]}
      youngs_modulus: {type: number, exclusiveMinimum: 0}
      poisson_ratio: {type: number, exclusiveMinimum: -1, maximum: 0.5}
      shear_modulus: {type: number, exclusiveMinimum: 0, description: "replaces E / (2 (1 + nu)), e.g. for timber"}
      density: {type: number, exclusiveMinimum: 0, description: "kg/m^3"}
      radius: {type: number, exclusiveMinimum: 0, description: "circle or tube (outer) radius"}
      radius_2: {type: number, exclusiveMinimum: 0, description: "second semi-axis of an elliptic section, normal to the shell"}
      wall_thickness: {type: number, exclusiveMinimum: 0, description: "tube wall"}
      width: {type: number, exclusiveMinimum: 0, description: "rectangle side b in the shell surface"}
      height: {type: number, exclusiveMinimum: 0, description: "rectangle side h normal to the shell (weak-axis bending)"}
      bending_strength: {type: number, exclusiveMinimum: 0, description: "design bending strength f_m"}
      axial_strength: {type: number, exclusiveMinimum: 0, description: "design axial strength f_a (default f_m)"}
      shear_strength: {type: number, exclusiveMinimum: 0, description: "design shear strength f_v"}
  start:
    description: >
      Where the search starts: the area-based initial guess (eqs. 19-20), the paper's Table 2
      design (its four targets with their parameters, 10 rods), e.g. to design other rods from
      the paper's optimum, or {design_of: NAME}: the final design of another target of the
      study with the same rods, optimizer and seed, e.g. a design for another rod or material.
    oneOf:
      - {type: string, enum: [initial, paper]}
      - type: object
        additionalProperties: false
        required: [design_of]
        properties:
          design_of: {type: string}
  search_override:
    description: >
      Per-target changes to the search settings: any subset of the keys of `search`, merged
      key by key over them (values checked again after merging). The key lists below are
      those of `search` (tests/pipeline/test_schema.py keeps them equal).
    type: object
    additionalProperties: false
    properties:
      refine: {type: boolean}
      certify: {type: boolean}
      start: {$ref: "#/definitions/start"}
      local_start_iterations: {type: integer, minimum: 0}
      threads: {type: integer, minimum: 1}
      fitness:
        type: object
        propertyNames:
          enum: [strain_limit, require_stable, final_angle_reading, graded, reject_loops,
                 shape_penalty_weight, nodes_per_cell, radius_bounds, measure, utilisation_limit,
                 max_total_iterations, rod]
      ga:
        type: object
        propertyNames:
          enum: [population_size, elite_fraction, crossover_fraction, crossover_ratio,
                 max_generations, max_stall_generations, function_tolerance, initial_spread,
                 stall_test]
      cmaes:
        type: object
        propertyNames:
          enum: [sigma0, population_size, max_evaluations, restarts, tolfun, tolx, restart_from]
      refinement:
        type: object
        propertyNames:
          enum: [samples_per_rod, max_evaluations, fd_step, tolerance, loss, loss_scale]
      certification:
        type: object
        propertyNames:
          enum: [candidates, max_iterations, tolerance, restoration_steps]

properties:
  targets:
    description: Target name -> surface, rod counts and optional overrides.
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z][A-Za-z0-9-]*$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [surface, rods]
      properties:
        surface: {$ref: "#/definitions/surface"}
        rods:
          description: Total rod counts to design this target with.
          type: array
          minItems: 1
          uniqueItems: true
          items: {$ref: "#/definitions/rods"}
        optimizers: {$ref: "#/definitions/optimizers"}
        search: {$ref: "#/definitions/search_override"}
        search_by_rods:
          description: >
            Changes to this target's search settings for some of its rod counts only, merged
            after `search` (e.g. a cheaper fitness resolution for 22 and 26 rods).
          type: array
          items:
            type: object
            additionalProperties: false
            required: [rods, search]
            properties:
              rods:
                type: array
                minItems: 1
                uniqueItems: true
                items: {$ref: "#/definitions/rods"}
              search: {$ref: "#/definitions/search_override"}
  run_targets:
    description: Names of the targets to run (null - every target of `targets`).
    type: [array, "null"]
    items: {type: string}
    uniqueItems: true
    default: null
  optimizers:
    $ref: "#/definitions/optimizers"
    default: [cmaes]
  seeds:
    description: Random seeds; every run is repeated for each.
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: integer, minimum: 0}
    default: [0]
  search:
    description: Inverse-design settings shared by all targets.
    type: object
    additionalProperties: false
    default: {}
    properties:
      refine:
        description: Refine the optimizer's best design by least squares on node-to-surface distances.
        type: boolean
        default: false
      certify:
        description: Choose and polish the final design at the reference resolution (gridshell.optimize.certify).
        type: boolean
        default: true
      start:
        $ref: "#/definitions/start"
        default: initial
      local_start_iterations:
        description: >
          SLSQP iterations at the search resolution from the start chromosome, with the exact
          gradients of the equilibrium, before the optimizer, whose first generation scores
          the best design found beside the start (gridshell.optimize.local). 0: none, the
          paper's method.
        type: integer
        minimum: 0
        default: 40
      threads:
        description: Cores (simulation worker processes) per inverse-design job.
        type: integer
        minimum: 1
        default: 1
      fitness:
        description: What makes a design valid, and the search-fidelity simulation.
        type: object
        additionalProperties: false
        default: {}
        properties:
          strain_limit: {type: number, exclusiveMinimum: 0, default: 0.01, description: "largest admissible absolute axial strain (1 = 100 %)"}
          require_stable: {type: boolean, default: true, description: "reject unstable equilibria"}
          final_angle_reading: {type: string, enum: [polar, parametric], default: polar, description: "reading of the final angles on an elliptic boundary"}
          graded: {type: ["boolean", "null"], default: null, description: "tell the optimizer graded finite penalties (true) or +inf (false) for infeasible designs; null: graded for CMA-ES, +inf for the GA as in the paper"}
          reject_loops: {type: ["boolean", "null"], default: null, description: "a rod loop (a station farther than 5 % of R_eq from the target) fails the search's checks; null: for CMA-ES, not for the GA, whose initial chromosome has loops; the reference checks and the certification always reject them"}
          shape_penalty_weight: {type: number, exclusiveMinimum: 0, default: 0.1, description: "graded value of a simulated shape over the strain limit, below the ground or with a rod loop: eq. (22) + weight * excess (gridshell.optimize.evaluation)"}
          nodes_per_cell: {type: integer, minimum: 1, default: 4, description: "rod edges per grid cell during the search"}
          radius_bounds:
            description: "bounds of the radius genes R_* (m)"
            type: array
            items: {type: number, exclusiveMinimum: 0}
            minItems: 2
            maxItems: 2
            default: [0.1, 3.0]
          measure: {type: string, enum: [node, station], default: node, description: "eq. (22) mean that scores a design: over the nodes (the paper's) or over stations fixed in rest arc length (the same at every nodes_per_cell)"}
          utilisation_limit: {type: ["number", "null"], exclusiveMinimum: 0, default: null, description: "largest admissible rod utilisation (1: the design strength; null: not checked); needs a rod with a bending_strength"}
          max_total_iterations: {type: integer, minimum: 1, default: 300, description: "Newton iterations a search simulation may take in all before it gives up (thin sections in the full model need more)"}
          rod: {$ref: "#/definitions/rod", default: {preset: paper-rod}}
      ga:
        description: Genetic algorithm (MATLAB ga option names in config/README.md).
        type: object
        additionalProperties: false
        default: {}
        properties:
          population_size: {type: integer, minimum: 2, default: 60}
          elite_fraction: {type: number, minimum: 0, maximum: 1, default: 0.05}
          crossover_fraction: {type: number, minimum: 0, maximum: 1, default: 0.65}
          crossover_ratio: {type: number, exclusiveMinimum: 0, default: 1.4}
          max_generations: {type: integer, minimum: 1, default: 100}
          max_stall_generations: {type: integer, minimum: 1, default: 30}
          function_tolerance: {type: number, minimum: 0, default: 1.0e-6}
          initial_spread: {type: [number, "null"], exclusiveMinimum: 0, default: 0.05, description: "std of the initial population around the initial chromosome, fraction of the bound range (null: uniform)"}
          stall_test: {type: string, enum: [average_change, geometric_weighted], default: average_change}
      cmaes:
        description: CMA-ES with IPOP restarts on genes scaled to [0, 1].
        type: object
        additionalProperties: false
        default: {}
        properties:
          sigma0: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.15, description: "initial step in scaled genes for 10 rods; scaled by 2/(h-1) for more rods (gridshell.optimize.run_settings.rod_scaled_sigma0)"}
          population_size: {type: [integer, "null"], minimum: 2, default: null, description: "first run's population (null: 2 (4 + 3 ln d), twice cma's default)"}
          max_evaluations: {type: integer, minimum: 1, default: 5000, description: "fitness evaluations over all restarts"}
          restarts: {type: integer, minimum: 0, default: 2}
          tolfun: {type: number, exclusiveMinimum: 0, default: 1.0e-9}
          tolx: {type: number, exclusiveMinimum: 0, default: 1.0e-8, description: "in scaled genes"}
          restart_from: {type: string, enum: [best, initial], default: best}
      refinement:
        description: Least-squares refinement of the best design.
        type: object
        additionalProperties: false
        default: {}
        properties:
          samples_per_rod: {type: integer, minimum: 1, default: 16}
          max_evaluations: {type: integer, minimum: 1, default: 20, description: "residual evaluations (each costs genes + 1 simulations)"}
          fd_step: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 1.0e-4, description: "finite-difference step, fraction of the bound range"}
          tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 1.0e-8}
          loss: {type: string, enum: [linear, soft_l1, huber, cauchy, arctan], default: soft_l1}
          loss_scale: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 0.05}
      certification:
        description: The final phase at the reference resolution (key reference).
        type: object
        additionalProperties: false
        default: {}
        properties:
          candidates: {type: integer, minimum: 1, default: 4, description: "best distinct feasible search designs simulated at the reference"}
          max_iterations: {type: integer, minimum: 0, default: 30, description: "SLSQP iterations of the local phase with exact gradients (0: candidates only)"}
          tolerance: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 1.0e-7, description: "SLSQP ftol"}
          restoration_steps: {type: integer, minimum: 0, default: 4, description: "Gauss-Newton feasibility steps on the constraints when no reference evaluation is valid (0: none)"}
  reference:
    description: Forward re-simulation of every final design at reference fidelity.
    type: object
    additionalProperties: false
    default: {}
    properties:
      solver: {type: string, enum: [static, dynamic], default: static}
      nodes_per_cell: {type: integer, minimum: 1, default: 32, description: "rod edges per grid cell (32: the accuracy study's choice, <= 1 mm and <= 1 % fitness error)"}
      coarse_nodes_per_cell: {type: ["integer", "null"], minimum: 1, default: 4, description: "nested solve: the continuation at this resolution, finished at nodes_per_cell (null: plain continuation at nodes_per_cell)"}
      snapshots:
        description: "actuation parameters recorded for the buckling sequence (static: lambda in [0, 1]; dynamic: time in s)"
        type: array
        items: {type: number, minimum: 0}
        default: [0.0, 0.1, 0.2, 1.0]
      eigenvalue: {type: boolean, default: true, description: "compute the smallest Hessian eigenvalue (N/m)"}
      max_total_iterations: {type: integer, minimum: 1, default: 300, description: "Newton iterations the re-simulation may take in all before it gives up"}
  studies:
    description: >
      Solver studies drawn beside the designs: "full" the whole study, "quick" its small
      subset (seconds), "none" skip it.
    type: object
    additionalProperties: false
    default: {}
    properties:
      solvers: {type: string, enum: [full, quick, none], default: full, description: "Fig. 9: joint methods, spring stiffness and time step on the paper's scene (gridshell study solvers)"}
      accuracy: {type: string, enum: [full, quick, none], default: full, description: "speed against error of the forward solve on the Table 2 designs, Pareto fronts (gridshell study accuracy)"}
