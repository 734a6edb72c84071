format: jb-book
root: chapters/00_intro
chapters:
  - file: chapters/01_method
  - file: chapters/03_long_horizon
