(* The Structured Text of the active-set FB_Redistribute (r >= 2), printed by
   modelgen/src/emit/st/active_set.rs: one section per METHOD (and BODY, the block's
   own statements), in the order of taut_core::redistribution. Tokens {M}, {N}, {R},
   {D} (r + 1), {LIMIT}, {PASSES}, ... and the tolerances are replaced by literals.
   A section runs from its `==== NAME` line to the next. *)
==== BODY
(* taut_core::redistribution::redistribute: the least-norm problem (steps 1-3); when it is
   infeasible, the weighted fallback (step 4, eqs. F1-F2). *)
LeastNorm(aW := aWrench);
aFirst := aLnForces;
nIterations := nLnIterations;
IF eLnStatus <> E_TautStatus.Infeasible THEN
    aForces := aLnForces;
    eStatus := eLnStatus;
    RETURN;
END_IF;
(* Stage 1 (eq. F1): a minimiser u1 of |W (J^T u + w)|^2 over the box, from the box vertex
   nearest the wrench-exact compromise aFirst. *)
WeightedLeastSquares();
IF NOT bWlsOk THEN
    (* The iteration limit or a singular free set: the least-norm compromise. *)
    aForces := aFirst;
    eStatus := E_TautStatus.Infeasible;
    RETURN;
END_IF;
(* Stage 2 (eq. F2): the least-norm forces realising the achieved wrench s* = -J^T u1. *)
AchievedWrench();
LeastNorm(aW := aAchieved);
nIterations := nIterations + nLnIterations;
(* Lexicographic choice: u2 (least norm) unless rounding made its weighted error
   measurably larger than u1's. *)
IF eLnStatus = E_TautStatus.Degenerate THEN
    Reset();
    aForces := aU1;
ELSE
    WeightedError(aU := aU1);
    fE1 := fErr;
    fTieScale := fErrScale;
    WeightedError(aU := aLnForces);
    fE2 := fErr;
    IF fE2 <= fE1 + {TIE} * fTieScale THEN
        aForces := aLnForces;
    ELSE
        aForces := aU1;
    END_IF;
END_IF;
eStatus := E_TautStatus.Infeasible;
==== Reset
FOR nI := 1 TO {M} DO
    aBound[nI] := 0;
END_FOR;
==== Degenerate
FOR nI := 1 TO {M} DO
    aLnForces[nI] := fUMin;
END_FOR;
eLnStatus := E_TautStatus.Degenerate;
nLnIterations := nIter;
==== LeastNorm
aTarget := aW;
(* A NaN or infinite input: degenerate, the warm start forgotten (tested on the bits). *)
bFinite := F_IsFinite(fUMin) AND F_IsFinite(fUMax);
FOR nK := 1 TO {N} DO
    bFinite := bFinite AND F_IsFinite(aTarget[nK]);
END_FOR;
FOR nI := 1 TO {M} DO
    FOR nK := 1 TO {N} DO
        bFinite := bFinite AND F_IsFinite(aJ[nI, nK]);
    END_FOR;
END_FOR;
IF NOT bFinite THEN
    Reset();
    IF F_IsFinite(fUMin) THEN
        fFill := fUMin;
    ELSE
        fFill := 0.0;
    END_IF;
    FOR nI := 1 TO {M} DO
        aLnForces[nI] := fFill;
    END_FOR;
    eLnStatus := E_TautStatus.Degenerate;
    nLnIterations := 0;
    RETURN;
END_IF;
(* Step 1: u = u_p + N z. *)
Space();
IF NOT bSpaceOk THEN
    Reset();
    nIter := 0;
    Degenerate();
    RETURN;
END_IF;
fForceScale := F_Max(ABS(fUMin), ABS(fUMax));
fUpMax := 0.0;
FOR nI := 1 TO {M} DO
    fUpMax := F_Max(fUpMax, ABS(aUp[nI]));
END_FOR;
fScale := F_Max(fForceScale, fUpMax);
fWidening := 0.0;
nIter := 0;
nActLen := 0;
FOR nK := 1 TO {R} DO
    aZ[nK] := 0.0;
END_FOR;
FOR nI := 1 TO {M} DO
    aStartBound[nI] := aBound[nI];
END_FOR;
(* Step 2, and step 3 when P(t) is empty. Every pass but the last takes an iteration, so
   {PASSES} passes are enough. *)
bVertex := FALSE;
bOptimal := FALSE;
FOR nPass := 1 TO {PASSES} DO
    bAtVertex := FALSE;
    IF bVertex THEN
        bVertex := FALSE;
        StartAtVertex();
        bAtVertex := bStarted;
    END_IF;
    IF NOT bAtVertex THEN
        WarmStart();
        IF NOT bStarted THEN
            Reset();
            Degenerate();
            RETURN;
        END_IF;
    END_IF;
    DualActiveSet();
    IF nOutcome = 0 THEN
        bOptimal := TRUE;
        EXIT;
    END_IF;
    IF nOutcome = 2 THEN
        Reset();
        Degenerate();
        RETURN;
    END_IF;
    (* The certificate proves t* >= t + increment; the dual simplex finds t* itself, G-I
       then projects onto the polytope widened by t*. *)
    fFloor := fWidening + F_Max(fIncrement, {VIOLATION} * (fScale + fWidening));
    Chebyshev();
    IF nChebyshev = 0 THEN
        fWidening := F_Max(fT, fFloor);
        bVertex := TRUE;
    ELSIF nChebyshev = 1 THEN
        fWidening := fFloor;
    ELSE
        Reset();
        Degenerate();
        RETURN;
    END_IF;
    ActiveToSet();
    FOR nI := 1 TO {M} DO
        aStartBound[nI] := aSet[nI];
    END_FOR;
END_FOR;
IF NOT bOptimal THEN
    (* Cannot happen (see above); as the iteration limit. *)
    Reset();
    Degenerate();
    RETURN;
END_IF;
ActiveToSet();
FOR nI := 1 TO {M} DO
    aBound[nI] := aSet[nI];
END_FOR;
(* u = u_p + N z, clamped (inside the box up to rounding, or up to t* for the
   compromise). *)
FOR nI := 1 TO {M} DO
    fS := 0.0;
    FOR nK := 1 TO {R} DO
        fS := fS + aBasis[nI, nK] * aZ[nK];
    END_FOR;
    aLnForces[nI] := F_Clamp(aUp[nI] + fS, fUMin, fUMax);
END_FOR;
IF fWidening > {FEASIBILITY} * fForceScale THEN
    eLnStatus := E_TautStatus.Infeasible;
ELSE
    eLnStatus := E_TautStatus.Ok;
    WrenchCheck();
    IF NOT bWrenchOk THEN
        Degenerate();
        RETURN;
    END_IF;
END_IF;
nLnIterations := nIter;
==== Space
aQr := aJ;
fRatio := 1.0;
FOR nK := 1 TO {N} DO
    (* Reflector k: H_k = I - beta_k v_k v_k^T, v_k zero above row k. *)
    fColumn := -0.0;
    FOR nI := 1 TO {M} DO
        fColumn := fColumn + aJ[nI, nK] * aJ[nI, nK];
    END_FOR;
    fTail := -0.0;
    FOR nI := nK TO {M} DO
        fTail := fTail + aQr[nI, nK] * aQr[nI, nK];
    END_FOR;
    fNorm := SQRT(fTail);
    IF aQr[nK, nK] > 0.0 THEN
        fAlpha := -fNorm;
    ELSE
        fAlpha := fNorm;
    END_IF;
    FOR nI := nK TO {M} DO
        aRefl[nK, nI] := aQr[nI, nK];
    END_FOR;
    aRefl[nK, nK] := aRefl[nK, nK] - fAlpha;
    fVtv := -0.0;
    FOR nI := nK TO {M} DO
        fVtv := fVtv + aRefl[nK, nI] * aRefl[nK, nI];
    END_FOR;
    IF NOT (fVtv > 0.0) OR NOT (fColumn > 0.0) THEN
        bSpaceOk := FALSE;
        RETURN;
    END_IF;
    IF fVtv <> 0.0 THEN
        aReflBeta[nK] := 2.0 / fVtv;
    END_IF;
    FOR nC := nK TO {N} DO
        fS := -0.0;
        FOR nI := nK TO {M} DO
            fS := fS + aRefl[nK, nI] * aQr[nI, nC];
        END_FOR;
        FOR nI := nK TO {M} DO
            aQr[nI, nC] := aQr[nI, nC] - aReflBeta[nK] * fS * aRefl[nK, nI];
        END_FOR;
    END_FOR;
    (* |R_kk| / |J_:,k| <= 1: the product is sqrt(det(J^T J)) / prod |J_:,k|. *)
    IF fColumn <> 0.0 THEN
        fRatio := fRatio * (fAlpha * fAlpha / fColumn);
    END_IF;
END_FOR;
IF NOT (fRatio > {DEGENERACY2}) THEN
    bSpaceOk := FALSE;
    RETURN;
END_IF;
(* R^T y = w (forward substitution), u_p = -Q [y; 0]. *)
FOR nI := 1 TO {M} DO
    aX[nI] := 0.0;
END_FOR;
FOR nK := 1 TO {N} DO
    fS := -0.0;
    FOR nI := 1 TO nK - 1 DO
        fS := fS + aQr[nI, nK] * aX[nI];
    END_FOR;
    fPivot := aQr[nK, nK];
    IF fPivot <> 0.0 THEN
        aX[nK] := (aTarget[nK] - fS) / fPivot;
    ELSE
        (* Rust: a non-finite y, so no space. *)
        bSpaceOk := FALSE;
        RETURN;
    END_IF;
END_FOR;
ApplyQ();
FOR nI := 1 TO {M} DO
    aUp[nI] := -aX[nI];
END_FOR;
(* N = Q_2: columns n + 1 .. m of Q. *)
FOR nC := 1 TO {R} DO
    FOR nI := 1 TO {M} DO
        aX[nI] := 0.0;
    END_FOR;
    aX[{N} + nC] := 1.0;
    ApplyQ();
    FOR nI := 1 TO {M} DO
        aBasis[nI, nC] := aX[nI];
    END_FOR;
END_FOR;
bSpaceOk := TRUE;
FOR nI := 1 TO {M} DO
    bSpaceOk := bSpaceOk AND F_IsFinite(aUp[nI]);
    FOR nC := 1 TO {R} DO
        bSpaceOk := bSpaceOk AND F_IsFinite(aBasis[nI, nC]);
    END_FOR;
END_FOR;
==== ApplyQ
FOR nK := {N} TO 1 BY -1 DO
    fS := -0.0;
    FOR nI := nK TO {M} DO
        fS := fS + aRefl[nK, nI] * aX[nI];
    END_FOR;
    FOR nI := nK TO {M} DO
        aX[nI] := aX[nI] - aReflBeta[nK] * fS * aRefl[nK, nI];
    END_FOR;
END_FOR;
==== Normal
FOR nK := 1 TO {R} DO
    IF nCon > 0 THEN
        aNormal[nK] := aBasis[nCon, nK];
    ELSE
        aNormal[nK] := -aBasis[-nCon, nK];
    END_IF;
END_FOR;
==== Rhs
IF nCon > 0 THEN
    fRhs := fUMax + fWidening - aUp[nCon];
ELSE
    fRhs := aUp[-nCon] - fUMin + fWidening;
END_IF;
==== Violation
Normal(nCon := nCon);
fS := 0.0;
FOR nK := 1 TO {R} DO
    fS := fS + aNormal[nK] * aZ[nK];
END_FOR;
Rhs(nCon := nCon);
fViolation := fS - fRhs;
==== PushActive
IF nActLen < {M} THEN
    nActLen := nActLen + 1;
    aActCon[nActLen] := nCon;
    aActMu[nActLen] := fMu;
END_IF;
==== RemoveActive
IF nAt >= 1 AND nAt <= nActLen THEN
    FOR nK := nAt TO nActLen - 1 DO
        aActCon[nK] := aActCon[nK + 1];
        aActMu[nK] := aActMu[nK + 1];
    END_FOR;
    nActLen := nActLen - 1;
END_IF;
==== ActiveToSet
FOR nI := 1 TO {M} DO
    aSet[nI] := 0;
END_FOR;
FOR nK := 1 TO nActLen DO
    nCon := aActCon[nK];
    IF nCon > 0 THEN
        aSet[nCon] := 1;
    ELSE
        aSet[-nCon] := -1;
    END_IF;
END_FOR;
==== Factor
nFacLen := 0;
bFacOk := TRUE;
FOR nK := 1 TO nActLen DO
    Normal(nCon := aActCon[nK]);
    FOR nI := 1 TO {R} DO
        aPa[nI] := aNormal[nI];
    END_FOR;
    Project();
    fS := 0.0;
    FOR nI := 1 TO {R} DO
        fS := fS + aPd[nI] * aPd[nI];
    END_FOR;
    fNorm := SQRT(fS);
    IF NOT (fNorm > {DEPENDENCE}) THEN
        bFacOk := FALSE;
        RETURN;
    END_IF;
    FOR nI := 1 TO nK - 1 DO
        aRf[nI, nK] := aPc[nI];
    END_FOR;
    aRf[nK, nK] := fNorm;
    IF fNorm <> 0.0 THEN
        FOR nI := 1 TO {R} DO
            aQ[nK, nI] := aPd[nI] / fNorm;
        END_FOR;
    END_IF;
    nFacLen := nK;
END_FOR;
==== Project
FOR nK := 1 TO {M} DO
    aPc[nK] := 0.0;
END_FOR;
FOR nI := 1 TO {R} DO
    aPd[nI] := aPa[nI];
END_FOR;
FOR nPass := 1 TO 2 DO
    FOR nK := 1 TO nFacLen DO
        fS := 0.0;
        FOR nI := 1 TO {R} DO
            fS := fS + aQ[nK, nI] * aPd[nI];
        END_FOR;
        aPc[nK] := aPc[nK] + fS;
        FOR nI := 1 TO {R} DO
            aPd[nI] := aPd[nI] - fS * aQ[nK, nI];
        END_FOR;
    END_FOR;
END_FOR;
==== SolveR
(* The pivots are norms above DEPENDENCE_TOLERANCE: never zero. *)
FOR nK := 1 TO {M} DO
    aSolveOut[nK] := 0.0;
END_FOR;
FOR nK := nFacLen TO 1 BY -1 DO
    fS := aSolveIn[nK];
    FOR nI := nK + 1 TO nFacLen DO
        fS := fS - aRf[nK, nI] * aSolveOut[nI];
    END_FOR;
    fPivot := aRf[nK, nK];
    IF fPivot <> 0.0 THEN
        aSolveOut[nK] := fS / fPivot;
    END_IF;
END_FOR;
==== SolveRt
(* The pivots are norms above DEPENDENCE_TOLERANCE: never zero. *)
FOR nK := 1 TO {M} DO
    aSolveOut[nK] := 0.0;
END_FOR;
FOR nK := 1 TO nFacLen DO
    fS := aSolveIn[nK];
    FOR nI := 1 TO nK - 1 DO
        fS := fS - aRf[nI, nK] * aSolveOut[nI];
    END_FOR;
    fPivot := aRf[nK, nK];
    IF fPivot <> 0.0 THEN
        aSolveOut[nK] := fS / fPivot;
    END_IF;
END_FOR;
==== Settle
Factor();
IF NOT bFacOk THEN
    bSettled := FALSE;
    RETURN;
END_IF;
FOR nK := 1 TO {M} DO
    aSolveIn[nK] := 0.0;
END_FOR;
FOR nK := 1 TO nActLen DO
    Rhs(nCon := aActCon[nK]);
    aSolveIn[nK] := fRhs;
END_FOR;
SolveRt();
FOR nK := 1 TO {M} DO
    aS[nK] := aSolveOut[nK];
END_FOR;
FOR nI := 1 TO {R} DO
    aZ[nI] := 0.0;
END_FOR;
FOR nK := 1 TO nFacLen DO
    FOR nI := 1 TO {R} DO
        aZ[nI] := aZ[nI] + aS[nK] * aQ[nK, nI];
    END_FOR;
END_FOR;
FOR nK := 1 TO {M} DO
    aSolveIn[nK] := aS[nK];
END_FOR;
SolveR();
FOR nK := 1 TO nActLen DO
    aActMu[nK] := -aSolveOut[nK];
END_FOR;
bSettled := TRUE;
==== WarmStart
nActLen := 0;
FOR nI := 1 TO {M} DO
    IF aStartBound[nI] <> 0 THEN
        IF nActLen >= {R} THEN
            EXIT;
        END_IF;
        PushActive(nCon := nI * aStartBound[nI], fMu := 0.0);
        Factor();
        IF NOT bFacOk THEN
            nActLen := nActLen - 1;
        END_IF;
    END_IF;
END_FOR;
(* At most r bounds, each pass but the last drops one: {R1} passes are enough. *)
FOR nPass := 1 TO {R1} DO
    Settle();
    IF NOT bSettled THEN
        (* Cannot happen (only independent bounds were kept); start cold. *)
        nActLen := 0;
        FOR nK := 1 TO {R} DO
            aZ[nK] := 0.0;
        END_FOR;
        bStarted := TRUE;
        RETURN;
    END_IF;
    nWorst := 0;
    FOR nK := 1 TO nActLen DO
        IF aActMu[nK] < 0.0 THEN
            IF nWorst = 0 THEN
                nWorst := nK;
            ELSIF aActMu[nK] < aActMu[nWorst] THEN
                nWorst := nK;
            END_IF;
        END_IF;
    END_FOR;
    IF nWorst = 0 THEN
        bStarted := TRUE;
        RETURN;
    END_IF;
    IF nIter >= {LIMIT} THEN
        bStarted := FALSE;
        RETURN;
    END_IF;
    nIter := nIter + 1;
    RemoveActive(nAt := nWorst);
END_FOR;
(* Cannot happen (see above); as the iteration limit. *)
bStarted := FALSE;
==== StartAtVertex
FOR nSkip := 1 TO nBasisLen DO
    nActLen := 0;
    FOR nK := 1 TO nBasisLen DO
        IF nK <> nSkip THEN
            PushActive(nCon := aBasisCon[nK], fMu := 0.0);
        END_IF;
    END_FOR;
    Settle();
    IF bSettled THEN
        bAll := TRUE;
        FOR nI := 1 TO nActLen DO
            bAll := bAll AND aActMu[nI] >= 0.0;
        END_FOR;
        IF bAll THEN
            bStarted := TRUE;
            RETURN;
        END_IF;
    END_IF;
END_FOR;
nActLen := 0;
FOR nK := 1 TO {R} DO
    aZ[nK] := 0.0;
END_FOR;
bStarted := FALSE;
==== MostViolated
fTol := {VIOLATION} * (fScale + fWidening);
nViolated := 0;
fWorst := 0.0;
FOR nI := 1 TO {M} DO
    FOR nSide := 1 TO 2 DO
        IF nSide = 1 THEN
            nCon := nI;
        ELSE
            nCon := -nI;
        END_IF;
        Violation(nCon := nCon);
        IF fViolation > fTol THEN
            bIn := FALSE;
            FOR nK := 1 TO nActLen DO
                bIn := bIn OR aActCon[nK] = nCon;
            END_FOR;
            IF NOT bIn AND (nViolated = 0 OR fViolation > fWorst) THEN
                nViolated := nCon;
                fWorst := fViolation;
            END_IF;
        END_IF;
    END_FOR;
END_FOR;
==== DualActiveSet
(* Every inner pass takes an iteration, every outer pass at least one inner pass but the
   last: {PASSES} passes of each are enough. *)
FOR nOuter := 1 TO {PASSES} DO
    MostViolated();
    IF nViolated = 0 THEN
        nOutcome := 0;
        RETURN;
    END_IF;
    nJ := nViolated;
    Normal(nCon := nJ);
    FOR nK := 1 TO {R} DO
        aAj[nK] := aNormal[nK];
    END_FOR;
    fMuJ := 0.0;
    FOR nInner := 1 TO {PASSES} DO
        IF nIter >= {LIMIT} THEN
            nOutcome := 2;
            RETURN;
        END_IF;
        nIter := nIter + 1;
        Factor();
        IF NOT bFacOk THEN
            nOutcome := 2;
            RETURN;
        END_IF;
        (* Primal direction d = (I - Q Q^T) a_j, dual direction r~ = R^-1 Q^T a_j. *)
        FOR nK := 1 TO {R} DO
            aPa[nK] := aAj[nK];
        END_FOR;
        Project();
        FOR nK := 1 TO {M} DO
            aSolveIn[nK] := aPc[nK];
        END_FOR;
        SolveR();
        FOR nK := 1 TO {M} DO
            aStep[nK] := aSolveOut[nK];
        END_FOR;
        Violation(nCon := nJ);
        fViol := F_PositivePart(fViolation);
        fD2 := 0.0;
        FOR nK := 1 TO {R} DO
            fD2 := fD2 + aPd[nK] * aPd[nK];
        END_FOR;
        bFull := fD2 > {DEPENDENCE2};
        (* Partial step: the first multiplier to reach zero. *)
        nPartial := 0;
        fPartial := 0.0;
        FOR nK := 1 TO nActLen DO
            fStepK := aStep[nK];
            IF fStepK > {STEP} THEN
                IF fStepK <> 0.0 THEN
                    fS := F_PositivePart(aActMu[nK]) / fStepK;
                END_IF;
                IF nPartial = 0 OR fS < fPartial THEN
                    nPartial := nK;
                    fPartial := fS;
                END_IF;
            END_IF;
        END_FOR;
        IF bFull THEN
            IF fD2 <> 0.0 THEN
                fFullStep := fViol / fD2;
            END_IF;
        END_IF;
        (* The Rust's full step is +inf when d = 0: a partial step is then taken if finite. *)
        bTakePartial := FALSE;
        IF nPartial > 0 THEN
            IF bFull THEN
                bTakePartial := fPartial < fFullStep;
            ELSE
                bTakePartial := F_IsFinite(fPartial);
            END_IF;
        END_IF;
        IF bTakePartial THEN
            fStepLen := fPartial;
            nDrop := nPartial;
        ELSIF bFull THEN
            fStepLen := fFullStep;
            nDrop := 0;
        ELSE
            (* a_j = A r~ with r~ <= 0: y = (1, -r~) >= 0, sum y_k a_k = 0, and
               sum y_k b_k = b_j - a_j^T z = -violation. *)
            FOR nK := 1 TO {M} DO
                aCertCon[nK] := nJ;
                aCertY[nK] := 0.0;
            END_FOR;
            nCertLen := 1;
            fWeight := 1.0;
            FOR nK := 1 TO nActLen DO
                fYk := F_PositivePart(-aStep[nK]);
                fWeight := fWeight + fYk;
                IF nCertLen < {M} THEN
                    nCertLen := nCertLen + 1;
                    aCertCon[nCertLen] := aActCon[nK];
                    aCertY[nCertLen] := fYk;
                END_IF;
            END_FOR;
            aCertY[1] := 1.0;
            (* The weight is at least 1. *)
            IF fWeight <> 0.0 THEN
                FOR nK := 1 TO nCertLen DO
                    aCertY[nK] := aCertY[nK] / fWeight;
                END_FOR;
                fIncrement := fViol / fWeight;
            END_IF;
            nOutcome := 1;
            RETURN;
        END_IF;
        FOR nK := 1 TO {R} DO
            aZ[nK] := aZ[nK] - fStepLen * aPd[nK];
        END_FOR;
        FOR nK := 1 TO nActLen DO
            aActMu[nK] := F_PositivePart(aActMu[nK] - fStepLen * aStep[nK]);
        END_FOR;
        fMuJ := fMuJ + fStepLen;
        IF nDrop = 0 THEN
            PushActive(nCon := nJ, fMu := fMuJ);
            EXIT;
        END_IF;
        RemoveActive(nAt := nDrop);
    END_FOR;
END_FOR;
(* Cannot happen (see above); as the iteration limit. *)
nOutcome := 2;
==== LpRow
Normal(nCon := nCon);
FOR nK := 1 TO {R} DO
    aLpRow[nK] := aNormal[nK];
END_FOR;
aLpRow[{D}] := -1.0;
==== AddToBasis
IF nBasisLen >= {D} THEN
    RETURN;
END_IF;
FOR nK := 1 TO nBasisLen DO
    IF aBasisCon[nK] = nCon THEN
        RETURN;
    END_IF;
END_FOR;
LpRow(nCon := nCon);
FOR nC := 1 TO {D} DO
    aG[nC] := aLpRow[nC];
END_FOR;
FOR nPass := 1 TO 2 DO
    FOR nK := 1 TO nBasisLen DO
        fS := 0.0;
        FOR nC := 1 TO {D} DO
            fS := fS + aOrtho[nK, nC] * aG[nC];
        END_FOR;
        FOR nC := 1 TO {D} DO
            aG[nC] := aG[nC] - fS * aOrtho[nK, nC];
        END_FOR;
    END_FOR;
END_FOR;
fS := 0.0;
FOR nC := 1 TO {D} DO
    fS := fS + aG[nC] * aG[nC];
END_FOR;
fNorm := SQRT(fS);
IF NOT (fNorm > {DEPENDENCE}) THEN
    RETURN;
END_IF;
IF fNorm <> 0.0 THEN
    FOR nC := 1 TO {D} DO
        aOrtho[nBasisLen + 1, nC] := aG[nC] / fNorm;
    END_FOR;
END_IF;
nBasisLen := nBasisLen + 1;
aBasisCon[nBasisLen] := nCon;
aBasisY[nBasisLen] := fWeight;
==== Chebyshev
FOR nK := 1 TO {M} DO
    aBasisCon[nK] := -1;
    aBasisY[nK] := 0.0;
END_FOR;
nBasisLen := 0;
FOR nK := 1 TO nCertLen DO
    AddToBasis(nCon := aCertCon[nK], fWeight := aCertY[nK]);
END_FOR;
(* Completed to d = r + 1 independent rows with zero weights. *)
FOR nI := 1 TO {M} DO
    IF nBasisLen >= {D} THEN
        EXIT;
    END_IF;
    AddToBasis(nCon := nI, fWeight := 0.0);
    IF nBasisLen >= {D} THEN
        EXIT;
    END_IF;
    AddToBasis(nCon := -nI, fWeight := 0.0);
END_FOR;
IF nBasisLen < {D} THEN
    nChebyshev := 1;
    RETURN;
END_IF;
(* Every pass but the last takes an iteration: {PASSES} passes are enough. *)
FOR nPass := 1 TO {PASSES} DO
    (* The primal vertex: g_k^T x = b0_k on the basis (b0 at widening 0). *)
    FOR nK := 1 TO {D} DO
        LpRow(nCon := aBasisCon[nK]);
        Rhs(nCon := aBasisCon[nK]);
        FOR nC := 1 TO {D} DO
            aLpG[nK, nC] := aLpRow[nC];
            aGa[nK, nC] := aLpRow[nC];
        END_FOR;
        aGb[nK] := fRhs - fWidening + 0.0;
    END_FOR;
    GaussSolve();
    IF NOT bGaussOk THEN
        nChebyshev := 1;
        RETURN;
    END_IF;
    fT := aGx[{D}];
    fTol := {VIOLATION} * (fScale + ABS(fT));
    nEntering := 0;
    fWorst := 0.0;
    FOR nI := 1 TO {M} DO
        FOR nSide := 1 TO 2 DO
            IF nSide = 1 THEN
                nCon := nI;
            ELSE
                nCon := -nI;
            END_IF;
            Normal(nCon := nCon);
            fS := 0.0;
            FOR nC := 1 TO {R} DO
                fS := fS + aNormal[nC] * aGx[nC];
            END_FOR;
            Rhs(nCon := nCon);
            fV := fS - fT - (fRhs - fWidening + 0.0);
            IF fV > fTol THEN
                bIn := FALSE;
                FOR nK := 1 TO {D} DO
                    bIn := bIn OR aBasisCon[nK] = nCon;
                END_FOR;
                IF NOT bIn AND (nEntering = 0 OR fV > fWorst) THEN
                    nEntering := nCon;
                    fWorst := fV;
                END_IF;
            END_IF;
        END_FOR;
    END_FOR;
    IF nEntering = 0 THEN
        nBasisLen := {D};
        nChebyshev := 0;
        RETURN;
    END_IF;
    IF nIter >= {LIMIT} THEN
        nChebyshev := 2;
        RETURN;
    END_IF;
    nIter := nIter + 1;
    (* g_e = sum_l alpha_l g_l: G^T alpha = g_e. *)
    FOR nK := 1 TO {D} DO
        FOR nC := 1 TO {D} DO
            aGa[nK, nC] := aLpG[nC, nK];
        END_FOR;
    END_FOR;
    LpRow(nCon := nEntering);
    FOR nK := 1 TO {D} DO
        aGb[nK] := aLpRow[nK];
    END_FOR;
    GaussSolve();
    IF NOT bGaussOk THEN
        nChebyshev := 1;
        RETURN;
    END_IF;
    FOR nK := 1 TO {D} DO
        aAlpha[nK] := aGx[nK];
    END_FOR;
    (* The ratio test keeps y >= 0. *)
    nLeave := 0;
    fTheta := 0.0;
    FOR nL := 1 TO {D} DO
        fAlphaL := aAlpha[nL];
        IF fAlphaL > {STEP} THEN
            IF fAlphaL <> 0.0 THEN
                fRatio := F_PositivePart(aBasisY[nL]) / fAlphaL;
            END_IF;
            IF nLeave = 0 OR fRatio < fTheta THEN
                nLeave := nL;
                fTheta := fRatio;
            END_IF;
        END_IF;
    END_FOR;
    IF nLeave = 0 THEN
        nChebyshev := 1;
        RETURN;
    END_IF;
    FOR nK := 1 TO {D} DO
        aBasisY[nK] := F_PositivePart(aBasisY[nK] - fTheta * aAlpha[nK]);
    END_FOR;
    aBasisCon[nLeave] := nEntering;
    aBasisY[nLeave] := fTheta;
END_FOR;
(* Cannot happen (see above); as the iteration limit. *)
nChebyshev := 2;
==== GaussSolve
FOR nC := 1 TO {D} DO
    nP := nC;
    FOR nR := nC + 1 TO {D} DO
        IF ABS(aGa[nR, nC]) > ABS(aGa[nP, nC]) THEN
            nP := nR;
        END_IF;
    END_FOR;
    fColMax := 0.0;
    FOR nR := 1 TO {D} DO
        fColMax := F_Max(fColMax, ABS(aGa[nR, nC]));
    END_FOR;
    IF NOT (ABS(aGa[nP, nC]) > {PIVOT} * fColMax) THEN
        bGaussOk := FALSE;
        RETURN;
    END_IF;
    IF nP <> nC THEN
        FOR nK := 1 TO {D} DO
            fSwap := aGa[nC, nK];
            aGa[nC, nK] := aGa[nP, nK];
            aGa[nP, nK] := fSwap;
        END_FOR;
        fSwap := aGb[nC];
        aGb[nC] := aGb[nP];
        aGb[nP] := fSwap;
    END_IF;
    fPivot := aGa[nC, nC];
    IF fPivot <> 0.0 THEN
        FOR nR := nC + 1 TO {D} DO
            fFactor := aGa[nR, nC] / fPivot;
            FOR nK := nC TO {D} DO
                aGa[nR, nK] := aGa[nR, nK] - fFactor * aGa[nC, nK];
            END_FOR;
            aGb[nR] := aGb[nR] - fFactor * aGb[nC];
        END_FOR;
    END_IF;
END_FOR;
FOR nK := 1 TO {D} DO
    aGx[nK] := 0.0;
END_FOR;
FOR nR := {D} TO 1 BY -1 DO
    fS := aGb[nR];
    FOR nK := nR + 1 TO {D} DO
        fS := fS - aGa[nR, nK] * aGx[nK];
    END_FOR;
    fPivot := aGa[nR, nR];
    IF fPivot <> 0.0 THEN
        aGx[nR] := fS / fPivot;
    END_IF;
END_FOR;
bGaussOk := TRUE;
FOR nK := 1 TO {D} DO
    bGaussOk := bGaussOk AND F_IsFinite(aGx[nK]);
END_FOR;
==== WeightedLeastSquares
nWlsLimit := nIterations + {WLS_LIMIT};
fMid := 0.5 * (fUMin + fUMax);
FOR nI := 1 TO {M} DO
    IF aFirst[nI] < fMid THEN
        aU1[nI] := fUMin;
    ELSE
        aU1[nI] := fUMax;
    END_IF;
    aFree[nI] := FALSE;
END_FOR;
FOR nK := 1 TO {N} DO
    aW2[nK] := {WEIGHTS}[nK] * {WEIGHTS}[nK];
END_FOR;
(* |W j_i| for the gradient tolerance. *)
FOR nI := 1 TO {M} DO
    fS := -0.0;
    FOR nK := 1 TO {N} DO
        fS := fS + aW2[nK] * aJ[nI, nK] * aJ[nI, nK];
    END_FOR;
    aRowNorm[nI] := SQRT(fS);
END_FOR;
bRegularised := FALSE;
(* Each outer pass but the last takes an inner step, each inner pass an iteration:
   {WLS_PASSES} passes of each are enough. *)
FOR nOuter := 1 TO {WLS_PASSES} DO
    (* Outer step: the most violated sign condition among the fixed cables. *)
    Gradient();
    nEnter := 0;
    fWorst := 0.0;
    nFreeCount := 0;
    FOR nI := 1 TO {M} DO
        IF aFree[nI] THEN
            nFreeCount := nFreeCount + 1;
        ELSE
            fTol := {GRADIENT} * aRowNorm[nI] * fWe;
            IF aU1[nI] <= fUMin THEN
                fViol := -aGrad[nI];
            ELSE
                fViol := aGrad[nI];
            END_IF;
            IF fViol > fTol AND (nEnter = 0 OR fViol > fWorst) THEN
                nEnter := nI;
                fWorst := fViol;
            END_IF;
        END_IF;
    END_FOR;
    (* A free cable off its subproblem optimum (after a regularised step) is improved
       before anything else enters. *)
    bUnsettled := FALSE;
    IF bRegularised THEN
        FOR nI := 1 TO {M} DO
            IF aFree[nI] THEN
                IF ABS(aGrad[nI]) > {GRADIENT} * aRowNorm[nI] * fWe THEN
                    bUnsettled := TRUE;
                END_IF;
            END_IF;
        END_FOR;
    END_IF;
    bRegularised := FALSE;
    IF NOT bUnsettled THEN
        IF nEnter = 0 THEN
            bWlsOk := TRUE;
            RETURN;
        END_IF;
        IF nFreeCount >= {N} THEN
            (* Cannot happen in exact arithmetic: optimal up to rounding. *)
            bWlsOk := TRUE;
            RETURN;
        END_IF;
        aFree[nEnter] := TRUE;
    END_IF;
    (* Inner steps. *)
    FOR nInner := 1 TO {WLS_PASSES} DO
        IF nIterations >= nWlsLimit THEN
            bWlsOk := FALSE;
            RETURN;
        END_IF;
        nIterations := nIterations + 1;
        Gradient();
        nLen := 0;
        FOR nI := 1 TO {M} DO
            IF aFree[nI] AND nLen < {N} THEN
                nLen := nLen + 1;
                aIndex[nLen] := nI;
            END_IF;
        END_FOR;
        (* H_FF = J_F W^2 J_F^T, lower Cholesky factor in place. *)
        FOR nA := 1 TO nLen DO
            FOR nB := 1 TO nA DO
                fS := -0.0;
                FOR nK := 1 TO {N} DO
                    fS := fS + aJ[aIndex[nA], nK] * aW2[nK] * aJ[aIndex[nB], nK];
                END_FOR;
                aH[nA, nB] := fS;
            END_FOR;
        END_FOR;
        FOR nC := 1 TO nLen DO
            fPivot := aH[nC, nC];
            FOR nK := 1 TO nC - 1 DO
                fPivot := fPivot - aH[nC, nK] * aH[nC, nK];
            END_FOR;
            (* A free row (nearly) dependent on the others: a small ridge keeps the step a
               descent direction (the next outer step settles the free cables). *)
            fRowScale := aRowNorm[aIndex[nC]] * aRowNorm[aIndex[nC]];
            fFloor := {DEPENDENCE2} * fRowScale;
            IF NOT (fRowScale > 0.0) THEN
                bWlsOk := FALSE;
                RETURN;
            END_IF;
            IF NOT (fPivot > fFloor) THEN
                bRegularised := TRUE;
                fPivot := fFloor;
            END_IF;
            aH[nC, nC] := SQRT(fPivot);
            fDiag := aH[nC, nC];
            FOR nR := nC + 1 TO nLen DO
                fS := aH[nR, nC];
                FOR nK := 1 TO nC - 1 DO
                    fS := fS - aH[nR, nK] * aH[nC, nK];
                END_FOR;
                IF fDiag <> 0.0 THEN
                    aH[nR, nC] := fS / fDiag;
                ELSE
                    (* Rust: a non-finite step (rows of norm below 1E-144). *)
                    bWlsOk := FALSE;
                    RETURN;
                END_IF;
            END_FOR;
        END_FOR;
        (* L L^T d = -g_F. *)
        FOR nR := 1 TO nLen DO
            fS := -aGrad[aIndex[nR]];
            FOR nK := 1 TO nR - 1 DO
                fS := fS - aH[nR, nK] * aDir[nK];
            END_FOR;
            fDiag := aH[nR, nR];
            IF fDiag <> 0.0 THEN
                aDir[nR] := fS / fDiag;
            ELSE
                bWlsOk := FALSE;
                RETURN;
            END_IF;
        END_FOR;
        FOR nR := nLen TO 1 BY -1 DO
            fS := aDir[nR];
            FOR nK := nR + 1 TO nLen DO
                fS := fS - aH[nK, nR] * aDir[nK];
            END_FOR;
            fDiag := aH[nR, nR];
            IF fDiag <> 0.0 THEN
                aDir[nR] := fS / fDiag;
            END_IF;
        END_FOR;
        (* The largest step alpha <= 1 in the box (a zero component: no bound). *)
        fStepMax := 1.0;
        nBlock := 0;
        FOR nA := 1 TO nLen DO
            nI := aIndex[nA];
            fDa := aDir[nA];
            IF fDa <> 0.0 THEN
                IF fDa > 0.0 THEN
                    fRoom := (fUMax - aU1[nI]) / fDa;
                ELSE
                    fRoom := (fUMin - aU1[nI]) / fDa;
                END_IF;
                IF fRoom < fStepMax THEN
                    fStepMax := F_PositivePart(fRoom);
                    nBlock := nA;
                END_IF;
            END_IF;
        END_FOR;
        FOR nA := 1 TO nLen DO
            nI := aIndex[nA];
            aU1[nI] := F_Clamp(aU1[nI] + fStepMax * aDir[nA], fUMin, fUMax);
        END_FOR;
        bFinite := TRUE;
        FOR nI := 1 TO {M} DO
            bFinite := bFinite AND F_IsFinite(aU1[nI]);
        END_FOR;
        IF NOT bFinite THEN
            bWlsOk := FALSE;
            RETURN;
        END_IF;
        IF nBlock = 0 THEN
            EXIT;
        END_IF;
        (* Fix the blocking cable and any other free cable that reached a bound. *)
        FOR nA := 1 TO nLen DO
            nI := aIndex[nA];
            IF nA = nBlock OR aU1[nI] <= fUMin OR aU1[nI] >= fUMax THEN
                IF aDir[nA] > 0.0 THEN
                    aU1[nI] := fUMax;
                ELSE
                    aU1[nI] := fUMin;
                END_IF;
                aFree[nI] := FALSE;
            END_IF;
        END_FOR;
    END_FOR;
END_FOR;
(* Cannot happen (see above); as the iteration limit. *)
bWlsOk := FALSE;
==== Gradient
FOR nK := 1 TO {N} DO
    fS := aWrench[nK];
    FOR nI := 1 TO {M} DO
        fS := fS + aJ[nI, nK] * aU1[nI];
    END_FOR;
    aE[nK] := fS;
END_FOR;
fS := -0.0;
FOR nK := 1 TO {N} DO
    fS := fS + aW2[nK] * aE[nK] * aE[nK];
END_FOR;
fWe := SQRT(fS);
FOR nI := 1 TO {M} DO
    fS := -0.0;
    FOR nK := 1 TO {N} DO
        fS := fS + aJ[nI, nK] * aW2[nK] * aE[nK];
    END_FOR;
    aGrad[nI] := fS;
END_FOR;
==== WeightedError
fF := F_Max(ABS(fUMin), ABS(fUMax));
fError := 0.0;
fWw := 0.0;
FOR nK := 1 TO {N} DO
    fE := aWrench[nK];
    FOR nI := 1 TO {M} DO
        fE := fE + aJ[nI, nK] * aU[nI];
    END_FOR;
    fW2 := {WEIGHTS}[nK] * {WEIGHTS}[nK];
    fError := fError + fW2 * fE * fE;
    fWw := fWw + fW2 * aWrench[nK] * aWrench[nK];
END_FOR;
fRows := 0.0;
FOR nI := 1 TO {M} DO
    fS := -0.0;
    FOR nK := 1 TO {N} DO
        fS := fS + {WEIGHTS}[nK] * {WEIGHTS}[nK] * aJ[nI, nK] * aJ[nI, nK];
    END_FOR;
    fRows := fRows + SQRT(fS);
END_FOR;
fErr := SQRT(fError);
fErrScale := SQRT(fWw) + fF * fRows;
==== AchievedWrench
FOR nK := 1 TO {N} DO
    fS := 0.0;
    FOR nI := 1 TO {M} DO
        fS := fS - aJ[nI, nK] * aU1[nI];
    END_FOR;
    aAchieved[nK] := fS;
END_FOR;
==== WrenchCheck
fResidual := 0.0;
fWMax := 0.0;
fJNorm := 0.0;
FOR nK := 1 TO {N} DO
    fS := aTarget[nK];
    fColumn := 0.0;
    FOR nI := 1 TO {M} DO
        fS := fS + aJ[nI, nK] * aLnForces[nI];
        fColumn := fColumn + ABS(aJ[nI, nK]);
    END_FOR;
    fResidual := F_Max(fResidual, ABS(fS));
    fWMax := F_Max(fWMax, ABS(aTarget[nK]));
    fJNorm := F_Max(fJNorm, fColumn);
END_FOR;
bWrenchOk := fResidual <= {WRENCH} * (fWMax + fForceScale * fJNorm);
