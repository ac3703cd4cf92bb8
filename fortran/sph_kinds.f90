!> Working precision and physical constants shared by every module.
module sph_kinds
  use, intrinsic :: iso_fortran_env, only: real32, real64, int64
  implicit none
  private
  public :: dp, sp, i8, pi, msg_len

  integer, parameter :: dp = real64      !< all state is double precision
  integer, parameter :: sp = real32      !< the pair loop's sums with physics.precision = "mixed"
  integer, parameter :: i8 = int64
  integer, parameter :: msg_len = 256     !< length of error messages returned to Python
  real(dp), parameter :: pi = 3.141592653589793238462643383279502884_dp
end module sph_kinds
