!----------------------------------------------------------------------
! jac_check.f90 -- compares the analytic derivatives of droploon.f90
! (FUNC, BCND, ICND with IJAC = 2) with central finite differences at a
! few states, for both formulations (NDIM = 5 with integral conditions,
! NDIM = 7 with area/volume states).  Stand-alone: link with droploon.f90,
!   gfortran -O2 droploon.f90 jac_check.f90 -o jac_check && ./jac_check
! Prints the largest relative mismatch; exits with status 1 if > 1e-6.
!----------------------------------------------------------------------
PROGRAM JAC_CHECK
  IMPLICIT NONE
  DOUBLE PRECISION :: WORST = 0.D0
  INTEGER :: NFAIL = 0
  INTEGER, PARAMETER :: NP = 7, NS = 5
  DOUBLE PRECISION STATES(7,NS), PARS(NP,NS)
  INTEGER K

  ! (r, z, psi, sigma_s, s0, a, v) and (lambda_A, P, alpha, rho, V/V0, -, -)
  STATES(:,1) = (/ 0.71D0, 0.30D0, 0.82D0, 1.30D0, 0.75D0, 1.1D0, 0.2D0 /)
  STATES(:,2) = (/ 0.48D0, 1.90D0, 2.70D0, 0.85D0, 2.55D0, 9.0D0, 3.1D0 /)
  STATES(:,3) = (/ 0.05D0, 0.001D0, 0.07D0, 2.10D0, 0.03D0, 0.01D0, 0.0D0 /)
  STATES(:,4) = (/ 1.40D0, 1.10D0, 1.40D0, 0.40D0, 1.50D0, 5.0D0, 1.0D0 /)
  STATES(:,5) = (/ 0.D0, 0.D0, 0.D0, 1.20D0, 2.D-6, 0.D0, 0.D0 /)  ! apex branch
  PARS(:,1) = (/ 1.3D0, 1.02D0, 1.0D0, 0.5D0, 1.4D0, 0.D0, 0.D0 /)
  PARS(:,2) = (/ 2.0D0, 2.86D0, 10.0D0, 0.5D0, 2.1D0, 0.D0, 0.D0 /)
  PARS(:,3) = (/ 1.7D0, 3.10D0, 4.0D0, 0.3D0, 1.9D0, 0.D0, 0.D0 /)
  PARS(:,4) = (/ 0.8D0, 0.20D0, 1.0D0, 0.8D0, 0.7D0, 0.D0, 0.D0 /)
  PARS(:,5) = (/ 1.5D0, 1.02D0, 1.0D0, 0.5D0, 1.6D0, 0.D0, 0.D0 /)

  DO K = 1, NS
     CALL CHECK_ONE(5, 5, 2, STATES(1:5,K), PARS(:,K), K, WORST, NFAIL)
     CALL CHECK_ONE(7, 9, 0, STATES(1:7,K), PARS(:,K), K, WORST, NFAIL)
  END DO
  WRITE(*,'(A,ES10.2,A,I0)') 'largest relative mismatch: ', WORST, '   entries > 1e-6: ', NFAIL
  IF (NFAIL > 0) STOP 1
END PROGRAM JAC_CHECK

SUBROUTINE CHECK_ONE(ND, NB, NI, U, PAR, K, WORST, NFAIL)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: ND, NB, NI, K
  DOUBLE PRECISION, INTENT(INOUT) :: WORST
  INTEGER, INTENT(INOUT) :: NFAIL
  DOUBLE PRECISION, INTENT(IN) :: U(ND), PAR(7)
  INTEGER, PARAMETER :: NP = 7
  DOUBLE PRECISION F(ND), F1(ND), F2(ND), DFDU(ND,ND), DFDP(ND,NP)
  DOUBLE PRECISION U0(ND), U1(ND), FB(NB), FB1(NB), FB2(NB), DBC(NB,2*ND+NP)
  DOUBLE PRECISION FI(2), FI1(2), FI2(2), DINT(2,ND+NP), DUM(9,2*ND+NP)
  DOUBLE PRECISION H, UU(ND), PP(NP)
  INTEGER ICP(3), I, J
  ICP = (/ 1, 2, 5 /)
  H = 1.D-6

  ! ---------------- FUNC
  CALL FUNC(ND, U, ICP, PAR, 2, F, DFDU, DFDP)
  DO J = 1, ND
     UU = U; UU(J) = U(J) + H
     CALL FUNC(ND, UU, ICP, PAR, 0, F2, DUM, DUM)
     UU(J) = U(J) - H
     CALL FUNC(ND, UU, ICP, PAR, 0, F1, DUM, DUM)
     DO I = 1, ND
        CALL CMP('FUNC dU  ', ND, I, J, K, DFDU(I,J), (F2(I) - F1(I))/(2*H))
     END DO
  END DO
  DO J = 1, 5
     PP = PAR; PP(J) = PAR(J) + H
     CALL FUNC(ND, U, ICP, PP, 0, F2, DUM, DUM)
     PP(J) = PAR(J) - H
     CALL FUNC(ND, U, ICP, PP, 0, F1, DUM, DUM)
     DO I = 1, ND
        CALL CMP('FUNC dP  ', ND, I, J, K, DFDP(I,J), (F2(I) - F1(I))/(2*H))
     END DO
  END DO
  ! ---------------- ICND
  IF (NI > 0) THEN
     CALL ICND(ND, PAR, ICP, NI, U, U, U, U, FI, 2, DINT)
     DO J = 1, ND
        UU = U; UU(J) = U(J) + H
        CALL ICND(ND, PAR, ICP, NI, UU, U, U, U, FI2, 0, DUM)
        UU(J) = U(J) - H
        CALL ICND(ND, PAR, ICP, NI, UU, U, U, U, FI1, 0, DUM)
        DO I = 1, NI
           CALL CMP('ICND dU  ', ND, I, J, K, DINT(I,J), (FI2(I) - FI1(I))/(2*H))
        END DO
     END DO
     DO J = 1, 5
        PP = PAR; PP(J) = PAR(J) + H
        CALL ICND(ND, PP, ICP, NI, U, U, U, U, FI2, 0, DUM)
        PP(J) = PAR(J) - H
        CALL ICND(ND, PP, ICP, NI, U, U, U, U, FI1, 0, DUM)
        DO I = 1, NI
           CALL CMP('ICND dP  ', ND, I, J, K, DINT(I,ND+J), (FI2(I) - FI1(I))/(2*H))
        END DO
     END DO
  END IF
  ! ---------------- BCND (U0 = state, U1 = state shifted)
  U0 = U; U1 = U + 0.1D0
  CALL BCND(ND, PAR, ICP, NB, U0, U1, FB, 2, DBC)
  DO J = 1, ND
     UU = U0; UU(J) = U0(J) + H
     CALL BCND(ND, PAR, ICP, NB, UU, U1, FB2, 0, DUM)
     UU(J) = U0(J) - H
     CALL BCND(ND, PAR, ICP, NB, UU, U1, FB1, 0, DUM)
     DO I = 1, NB
        CALL CMP('BCND dU0 ', ND, I, J, K, DBC(I,J), (FB2(I) - FB1(I))/(2*H))
     END DO
     UU = U1; UU(J) = U1(J) + H
     CALL BCND(ND, PAR, ICP, NB, U0, UU, FB2, 0, DUM)
     UU(J) = U1(J) - H
     CALL BCND(ND, PAR, ICP, NB, U0, UU, FB1, 0, DUM)
     DO I = 1, NB
        CALL CMP('BCND dU1 ', ND, I, J, K, DBC(I,ND+J), (FB2(I) - FB1(I))/(2*H))
     END DO
  END DO
  DO J = 1, 5
     PP = PAR; PP(J) = PAR(J) + H
     CALL BCND(ND, PP, ICP, NB, U0, U1, FB2, 0, DUM)
     PP(J) = PAR(J) - H
     CALL BCND(ND, PP, ICP, NB, U0, U1, FB1, 0, DUM)
     DO I = 1, NB
        CALL CMP('BCND dP  ', ND, I, J, K, DBC(I,2*ND+J), (FB2(I) - FB1(I))/(2*H))
     END DO
  END DO

CONTAINS

  SUBROUTINE CMP(WHAT, ND, I, J, K, ANA, NUM)
    CHARACTER(*), INTENT(IN) :: WHAT
    INTEGER, INTENT(IN) :: ND, I, J, K
    DOUBLE PRECISION, INTENT(IN) :: ANA, NUM
    DOUBLE PRECISION ERR
    ERR = ABS(ANA - NUM)/MAX(1.D0, ABS(NUM))
    WORST = MAX(WORST, ERR)
    IF (ERR > 1.D-6) THEN
       NFAIL = NFAIL + 1
       WRITE(*,'(A,A,4I3,2ES22.13)') 'MISMATCH ', WHAT, ND, K, I, J, ANA, NUM
    END IF
  END SUBROUTINE CMP

END SUBROUTINE CHECK_ONE

! PVLS in droploon.f90 calls AUTO's GETP; a stub suffices here.
DOUBLE PRECISION FUNCTION GETP(CODE, IC, UPS)
  IMPLICIT NONE
  CHARACTER(*), INTENT(IN) :: CODE
  INTEGER, INTENT(IN) :: IC
  DOUBLE PRECISION, INTENT(IN) :: UPS(*)
  GETP = 0.D0
END FUNCTION GETP
