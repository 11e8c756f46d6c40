# Four times the default CMA-ES budget (config/config.yaml: 1500 evaluations), merged last.
search: {cmaes: {max_evaluations: 6000}}
