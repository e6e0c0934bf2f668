console.log("grainflow");
