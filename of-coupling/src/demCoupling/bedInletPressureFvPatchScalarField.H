/*---------------------------------------------------------------------------*\
    foamdem: bedInletPressure, the pressure at an inlet whose flux another condition fixes
    (superficialVelocityInlet), for a bed that rests on that inlet.

    The pressure equation sees the patch as zeroGradient (no flux correction, so the flux the
    velocity condition prescribes enters unchanged), but the patch VALUE is extrapolated
    linearly from the owner cell c and the cell o across c's opposite face, along the patch
    normal n (s = n.(x - x_b), the distance from the face):

        p_b = p_c - s_c (p_o - p_c) / (s_o - s_c)

    Why: the Gauss gradient of the inlet cell is (sum_f p_f S_f)/V. With zeroGradient,
    p_b = p_c, so on a uniform mesh the cell's gradient is (p_2 - p_1)/(2 dz), half the true
    one. A bed that rests on the inlet then gets half the pressure-gradient force in its first
    cell layer (model A: -V_p grad p carries (1 - eps) of the buoyant weight) and, through
    U_c = HbyA - rAU alpha grad p, half the slip: that layer stays packed at any velocity
    (issue 16). With p_b extrapolated the Gauss gradient there equals the interior difference
    (p_2 - p_1)/dz, for the fluid and for the particles. The same one-sided second-order
    boundary closure as a finite-difference code takes at a Neumann boundary for a first
    derivative (e.g. Ferziger & Peric, Computational Methods for Fluid Dynamics, 3rd ed.,
    2002, sec. 8.10: boundary values by extrapolation from the inner nodes).

    A face whose owner has no interior cell across (one-cell-thick mesh, or a processor
    boundary there) keeps p_b = p_c.

    closure momentum: the first cell's gradient from its own steady momentum balance instead,
    0 = -P grad p - Ksl/rho (U - Us) + fExplicit/rho (P = alpha in model A, 1 in model B),

        p_b = p_c + grad p . (x_b - x_c),

    so a first cell looser than the second is not pushed by the second's gradient (the
    extrapolation does that, and empties the first layer somewhat at high velocity).

        inlet { type bedInletPressure; closure extrapolated; }   // or momentum
\*---------------------------------------------------------------------------*/
#ifndef bedInletPressureFvPatchScalarField_H
#define bedInletPressureFvPatchScalarField_H

#include "zeroGradientFvPatchFields.H"

namespace Foam
{

class bedInletPressureFvPatchScalarField
:
    public zeroGradientFvPatchScalarField
{
    //- Per face: the cell across the owner's opposite face, -1 if none
    mutable labelList across_;

    //- extrapolated or momentum
    word closure_;

    //- Fluid density (p is kinematic), for the momentum closure
    scalar rho_ = 1;

    //- Model A: the fluid carries alpha grad p
    bool modelA_ = true;

    //- Fills across_ (the mesh is static)
    void findAcross() const;

public:

    TypeName("bedInletPressure");

    bedInletPressureFvPatchScalarField
    (
        const fvPatch&,
        const DimensionedField<scalar, volMesh>&
    );

    bedInletPressureFvPatchScalarField
    (
        const fvPatch&,
        const DimensionedField<scalar, volMesh>&,
        const dictionary&
    );

    bedInletPressureFvPatchScalarField
    (
        const bedInletPressureFvPatchScalarField&,
        const fvPatch&,
        const DimensionedField<scalar, volMesh>&,
        const fvPatchFieldMapper&
    );

    bedInletPressureFvPatchScalarField(const bedInletPressureFvPatchScalarField&);

    bedInletPressureFvPatchScalarField
    (
        const bedInletPressureFvPatchScalarField&,
        const DimensionedField<scalar, volMesh>&
    );

    virtual tmp<fvPatchScalarField> clone() const
    {
        return tmp<fvPatchScalarField>(new bedInletPressureFvPatchScalarField(*this));
    }

    virtual tmp<fvPatchScalarField> clone(const DimensionedField<scalar, volMesh>& iF) const
    {
        return tmp<fvPatchScalarField>(new bedInletPressureFvPatchScalarField(*this, iF));
    }

    //- p_b extrapolated from the owner and the cell across it
    virtual void evaluate(const Pstream::commsTypes commsType = Pstream::commsTypes::blocking);

    virtual void write(Ostream&) const;
};

} // End namespace Foam

#endif
