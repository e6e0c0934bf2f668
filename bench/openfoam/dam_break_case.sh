# Shared by run_interfoam_dam_break.sh and interfoam_wall_column_study.sh (source it): the OpenFOAM set-up and
# the Martin & Moyce dam-break case on interFoam's damBreak tutorial (geometry 0.6 x 0.3 m, column
# 0.05715 x 0.1143 m, water 998.2 kg/m3 / 1.0018e-6 m2/s, air 1.2 kg/m3 / 1.5e-5 m2/s, sigma 0,
# maxCo = maxAlphaCo = 0.5).

# Installs OpenFOAM from Debian if needed and loads its environment (WM_PROJECT_DIR etc.).
openfoam_environment() {
  TUT=/usr/share/doc/openfoam-examples/examples/multiphase/interFoam/laminar/damBreak/damBreak
  if ! command -v interFoam >/dev/null || [ ! -d "$TUT" ]; then
    echo "installing OpenFOAM (Debian package openfoam)" >&2
    apt-get install -y openfoam >&2
  fi
  # OpenFOAM environment (WM_PROJECT_DIR etc.); the Debian bashrc parses "$@", so clear it first and silence
  # its complaints about helper scripts Debian does not ship.
  set +eu
  set --
  . /usr/share/openfoam/etc/bashrc > /dev/null 2>&1
  set -eu
}

# make_dam_break_case CASE NX NY END_TIME WRITE_INTERVAL: the case in the (empty) folder CASE on an NX x NY x 1
# grid, run to END_TIME with fields written every WRITE_INTERVAL seconds.
make_dam_break_case() {
  local CASE=$1 NX=$2 NY=$3 TEND=$4 WRITE=$5
cp -r "$TUT"/. "$CASE"/
cp "$CASE"/0/alpha.water.orig "$CASE"/0/alpha.water
cat > "$CASE"/system/blockMeshDict <<EOD
FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }
scale 1;
vertices ( (0 0 0) (0.6 0 0) (0.6 0.3 0) (0 0.3 0) (0 0 0.002857) (0.6 0 0.002857) (0.6 0.3 0.002857) (0 0.3 0.002857) );
blocks ( hex (0 1 2 3 4 5 6 7) ($NX $NY 1) simpleGrading (1 1 1) );
boundary (
  leftWall { type wall; faces ((0 4 7 3)); }
  rightWall { type wall; faces ((2 6 5 1)); }
  lowerWall { type wall; faces ((1 5 4 0)); }
  atmosphere { type patch; faces ((3 7 6 2)); }
  defaultFaces { type empty; faces ((0 3 2 1) (4 5 6 7)); }
);
EOD
cat > "$CASE"/system/setFieldsDict <<'EOD'
FoamFile { version 2.0; format ascii; class dictionary; object setFieldsDict; }
defaultFieldValues ( volScalarFieldValue alpha.water 0 );
regions ( boxToCell { box (0 0 -1) (0.05715 0.1143 1); fieldValues ( volScalarFieldValue alpha.water 1 ); } );
EOD
cat > "$CASE"/constant/transportProperties <<'EOD'
FoamFile { version 2.0; format ascii; class dictionary; object transportProperties; }
phases (water air);
water { transportModel Newtonian; nu 1.0018e-06; rho 998.2; }
air { transportModel Newtonian; nu 1.5e-05; rho 1.2; }
sigma 0;
EOD
sed -i -e "s/^endTime .*/endTime         $TEND;/" -e 's/^maxCo .*/maxCo           0.5;/' \
  -e 's/^maxAlphaCo .*/maxAlphaCo      0.5;/' -e "s/^writeInterval .*/writeInterval   $WRITE;/" \
  -e 's/^#sinclude.*//' "$CASE"/system/controlDict
}
