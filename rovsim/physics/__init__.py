"""pymunk side-view crossings, the quasi-static force balance as a linear program, crossing limits and delays. With rovsim.sim.map.disc_index, the only importers of pymunk."""
