# Spack environment of ballastdem's stack (docs/cluster.md):
#   spack env create ballastdem docs/cluster/spack.yaml && spack env activate ballastdem
#   spack concretize -f && spack install
# The versions are those the code is built and tested with on Debian 12 (docs/cluster.md); newer
# minor releases are expected to work. Use the site's MPI as an external package (packages.yaml)
# when it has one: the MPI must match the one Slurm launches with.
spack:
  specs:
  - openmpi@4.1
  - petsc@3.18 +mpi +hdf5 ~hypre ~superlu-dist ~mumps ~fortran
  - hdf5@1.10 +mpi +hl
  - metis@5.1
  - eigen@3.4
  - googletest@1.12
  - cmake@3.25:
  - pkgconf
  - py-h5py +mpi ^hdf5@1.10 +mpi
  - py-numpy
  - py-scipy
  - py-matplotlib
  concretizer:
    unify: true
  view: true
