# Bond and clump tests arrive with issue 4.
