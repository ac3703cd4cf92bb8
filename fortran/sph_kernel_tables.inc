! Body of kernel_tables (double precision) and kernel_tables_sp (single, for the pair loop
! of physics.precision = "mixed"): included by sph_kernels.f90 with the kind wp set, so that
! each kernel's formulas are written once.
! meson does not see Fortran include files (mesonbuild/meson#11549): after editing this
! file, touch fortran/sph_kernels.f90 (or rebuild from scratch) so that it is recompiled.
    integer, intent(in) :: kernel, n
    real(wp), intent(in) :: h, r2(n)
    real(wp), intent(out) :: f(n), w(n)
    real(wp) :: adw, adf, q, t, ih
    integer :: k

    ih = 1.0_wp / h
    select case (kernel)
    case (KERNEL_GAUSSIAN)
      ! W = (exp(-q^2) - exp(-4)) / (pi h^2 (1 - 5 exp(-4))): exactly normalised on q <= 2;
      ! dW/dr = -2 q exp(-q^2) / (pi h^3 (1 - 5 e^-4))
      adw = 1.0_wp / (real(pi, wp) * h * h * (1.0_wp - 5.0_wp * real(e4, wp)))
      adf = -2.0_wp / (real(pi, wp) * h**4 * (1.0_wp - 5.0_wp * real(e4, wp)))
      do k = 1, n
        q = sqrt(r2(k)) * ih
        f(k) = merge(adf * exp(-q * q), 0.0_wp, q < 2.0_wp)
        q = min(q, 2.0_wp)
        w(k) = adw * (exp(-q * q) - real(e4, wp))
      end do
    case (KERNEL_QUADRATIC)
      ! W = 3/(2 pi h^2) (q^2/4 - q + 1), 0 <= q <= 2 (Johnson, Stryk & Beissel 1996);
      ! dW/dq = 3/(2 pi h^2) (q/2 - 1)  ->  F = 3/(2 pi h^4) (1/2 - 1/q)
      adw = 1.5_wp / (real(pi, wp) * h * h)
      adf = 1.5_wp / (real(pi, wp) * h**4)
      do k = 1, n
        q = max(sqrt(r2(k)) * ih, 1.0e-12_wp)
        f(k) = adf * min(0.5_wp - 1.0_wp / q, 0.0_wp)
        q = min(q, 2.0_wp)
        w(k) = adw * (0.25_wp * q * q - q + 1.0_wp)
      end do
    case (KERNEL_CUBIC)
      ! Monaghan & Lattanzio (1985), alpha_D = 10/(7 pi h^2);
      ! dW/dq = alpha_D (-3 q + 9/4 q^2) for q < 1, -3/4 alpha_D (2 - q)^2 for 1 <= q < 2
      adw = 10.0_wp / (7.0_wp * real(pi, wp) * h * h)
      adf = 10.0_wp / (7.0_wp * real(pi, wp) * h**4)
      do k = 1, n
        q = max(sqrt(r2(k)) * ih, 1.0e-12_wp)
        t = max(2.0_wp - q, 0.0_wp)
        if (q < 1.0_wp) then
          f(k) = adf * (-3.0_wp + 2.25_wp * q)
          w(k) = adw * (1.0_wp - 1.5_wp * q * q + 0.75_wp * q * q * q)
        else
          f(k) = -0.75_wp * adf * t * t / q
          w(k) = adw * 0.25_wp * t * t * t
        end if
      end do
    case (KERNEL_WENDLAND)
      ! Wendland C2: alpha_D (1 - q/2)^4 (2q + 1), alpha_D = 7/(4 pi h^2);
      ! dW/dq = -5 alpha_D q (1 - q/2)^3  ->  F = -5 alpha_D (1 - q/2)^3 / h^2
      adw = 7.0_wp / (4.0_wp * real(pi, wp) * h * h)
      adf = -35.0_wp / (4.0_wp * real(pi, wp) * h**4)
      do k = 1, n
        q = sqrt(r2(k)) * ih
        t = max(1.0_wp - 0.5_wp * q, 0.0_wp)
        f(k) = adf * t * t * t
        w(k) = adw * t * t * t * t * (2.0_wp * q + 1.0_wp)
      end do
    case default
      f = 0.0_wp
      w = 0.0_wp
    end select
