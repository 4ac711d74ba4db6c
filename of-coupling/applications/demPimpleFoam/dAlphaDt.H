// d(alpha)/dt of continuity, d(alpha)/dt + div(alpha U) = 0, or 0 when ddtAlpha is off.
//
// ddtAlphaParticleFlux off: the time difference of the voidage the DEM sent,
//     (alpha^n - alpha^(n-1))/dt.
// A cell's alpha moves in jumps as the particles' volume samples cross its faces, so this
// difference is white noise from step to step; the pressure follows it within the step
// (incompressible), and the pressure drop of a liquid-fluidised bed then jumps by 20-50 % of
// W/A from one fluid step to the next, anti-correlated (lag-1 about -0.3 to -0.5: the
// difference of white noise; ddtAlpha off takes it to 2 %, issue 16).
//
// ddtAlphaParticleFlux on: the same term from the solid phase's own continuity,
//     d(1 - alpha)/dt + div((1 - alpha) Us) = 0   =>   d(alpha)/dt = div((1 - alpha) Us),
// the averaged equations' form (Anderson & Jackson 1967, Ind. Eng. Chem. Fundam. 6, 527-539),
// with Us the particles' volume-averaged velocity the DEM sends. It follows the particles'
// motion as the time difference does on average, without its sampling jumps. No particle
// volume crosses the boundary (walls, inlet and outlet close the DEM's domain), so the
// boundary fluxes are zero and the term adds no net fluid volume: sum V d(alpha)/dt = 0, as
// for the time difference of a conserved particle volume.
if (ddtAlpha)
{
    if (ddtAlphaParticleFlux)
    {
        surfaceScalarField phiSolid("phiSolid", fvc::flux((1 - alpha)*Us));
        surfaceScalarField::Boundary& phiSolidBf = phiSolid.boundaryFieldRef();
        forAll(phiSolidBf, patchi)
        {
            if (!phiSolidBf[patchi].coupled())
            {
                phiSolidBf[patchi] = 0;
            }
        }
        dAlphaDt = fvc::div(phiSolid);
    }
    else
    {
        dAlphaDt = fvc::ddt(alpha);
    }
}
