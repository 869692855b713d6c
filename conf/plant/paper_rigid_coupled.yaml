# Model B (§4.1): the paper's literal rigid-coupled equations (17)-(20) with the corrected (24).
model: paper_rigid_coupled
cable_unilateral: false
