format: jb-book
root: chapters/00_intro
parts:
  - caption: The paper, reproduced
    numbered: true
    chapters:
      - file: chapters/01_method
      - file: chapters/02_fit_quality
      - file: chapters/03_long_horizon
      - file: chapters/04_learned_hamiltonian
      - file: chapters/05_energy_stratified
      - file: chapters/06_sample_efficiency
      - file: chapters/07_compute_cost
      - file: chapters/08_verlet_diagnostic
      - file: chapters/09_kepler
  - caption: Beyond the paper
    numbered: true
    chapters:
      - file: chapters/10_remedies
      - file: chapters/11_exact_references
      - file: chapters/12_henon_heiles
      - file: chapters/13_statistics
      - file: chapters/14_double_pendulum
      - file: chapters/15_baselines
      - file: chapters/16_ladder
  - caption: Apparatus
    chapters:
      - file: chapters/references
      - file: chapters/execution
      - file: chapters/citation
