# conda-forge route: `conda env create -f environment.yml && conda activate reebkin`
# (the pip route is `bash scripts/setup.sh`, see README.md). pybullet and kimimaro come from PyPI.
name: reebkin
channels:
  - conda-forge
dependencies:
  - python=3.11
  - snakemake>=9,<10
  - numpy>=2.0
  - scipy>=1.12
  - open3d>=0.19
  - scikit-image>=0.24
  - pandas>=2.2
  - pyarrow>=15
  - pyyaml>=6
  - jsonschema>=4
  - networkx>=3.2
  - lazy_loader>=0.4
  - threadpoolctl>=3.1
  - matplotlib>=3.8
  - imageio>=2.34
  - pytest>=8
  - pytest-xdist>=3
  - pip
  - pip:
      - opencv-contrib-python-headless>=4.10
      - pybullet>=3.2.6
      - kimimaro>=4
      - potpourri3d>=1.0
      - snakemake-executor-plugin-slurm>=2.8,<3
      - -e .
